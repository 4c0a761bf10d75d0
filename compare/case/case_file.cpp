// The case schema: every key once, with its type, unit, default and allowed range. Parsing walks
// the TOML tables and rejects anything the schema does not know, so a typo is never ignored.
#include "compare/case/case_file.hpp"
#include "compare/case/toml_input.hpp"
#include "compare/io/number_text.hpp"

#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <fstream>
#include <variant>

#include <toml++/toml.h>

namespace silo {

CaseError::CaseError(const std::string& file, const std::string& key, const std::string& reason)
    : std::runtime_error(file + ": key '" + key + "': " + reason), file_(file), key_(key) {}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// An interval with open or closed ends, printed as the user reads it: "(0, 1]".
struct Range {
  double lo = -kInf, hi = kInf;
  bool lo_open = true, hi_open = true;
  double also = std::numeric_limits<double>::quiet_NaN();  // one more allowed value (a "use the default" mark)
  bool contains(double v) const {
    if (v == also) return true;
    const bool above = lo_open ? v > lo : v >= lo;
    const bool below = hi_open ? v < hi : v <= hi;
    return above && below && !std::isnan(v);
  }
  std::string text() const {
    std::ostringstream s;
    auto num = [&](double v) {
      if (std::isinf(v)) s << (v < 0 ? "-inf" : "inf");
      else s << v;
    };
    s << (lo_open ? "(" : "[");
    num(lo);
    s << ", ";
    num(hi);
    s << (hi_open ? ")" : "]");
    if (!std::isnan(also)) {
      s << " or ";
      num(also);
    }
    return s.str();
  }
};

using Value = std::variant<double, std::int64_t, bool, std::string>;

struct KeyDef {
  CaseKeyInfo info;
  Range range;                          // numbers
  std::vector<std::string> choices;     // strings; empty = any
  std::function<void(Case&, const Value&)> set;
  std::function<Value(const Case&)> get;
};

std::string value_text(const Value& v) {
  std::ostringstream s;
  std::visit([&](const auto& x) {
    using T = std::decay_t<decltype(x)>;
    if constexpr (std::is_same_v<T, bool>) s << (x ? "true" : "false");
    else if constexpr (std::is_same_v<T, std::string>) s << '"' << x << '"';
    else s << x;
  }, v);
  return s.str();
}

template <class S, class T>
KeyDef make_key(const char* section, const char* key, S Case::*sec, T S::*member, const char* unit,
                Range range, const char* description, std::vector<std::string> choices = {}) {
  KeyDef k;
  k.range = range;
  k.choices = std::move(choices);
  k.set = [sec, member](Case& c, const Value& v) { (c.*sec).*member = std::get<T>(v); };
  k.get = [sec, member](const Case& c) -> Value { return (c.*sec).*member; };
  const Case defaults{};
  std::string type;
  if constexpr (std::is_same_v<T, double>) type = "real";
  else if constexpr (std::is_same_v<T, std::int64_t>) type = "integer";
  else if constexpr (std::is_same_v<T, bool>) type = "boolean";
  else type = "string";
  std::string range_text;
  if constexpr (std::is_same_v<T, double> || std::is_same_v<T, std::int64_t>) range_text = range.text();
  else if constexpr (std::is_same_v<T, std::string>) {
    for (const auto& ch : k.choices) range_text += (range_text.empty() ? "" : ", ") + ("\"" + ch + "\"");
  } else range_text = "true, false";
  k.info = {section, key, type, unit, value_text(k.get(defaults)), range_text, description};
  return k;
}

Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }
Range positive() { return {0, kInf, true, true}; }
Range non_negative() { return {0, kInf, false, true}; }

const std::vector<KeyDef>& schema() {
  static const std::vector<KeyDef> keys = [] {
    using C = Case;
    std::vector<KeyDef> k;
    k.push_back(make_key("silo", "width", &C::silo, &SiloSpec::width, "d", positive(),
                         "silo width W between the side walls"));
    k.push_back(make_key("silo", "orifice", &C::silo, &SiloSpec::orifice, "d", non_negative(),
                         "orifice width D, centred on the axis; 0 closes the silo"));
    k.push_back(make_key("silo", "fill_height", &C::silo, &SiloSpec::fill_height, "d", positive(),
                         "fill height H kept by reinsertion"));
    k.push_back(make_key("grains", "polydispersity", &C::grains, &GrainSpec::polydispersity, "1",
                         Range{0, 1, false, true}, "diameters uniform in [1-p, 1+p] d"));
    k.push_back(make_key("grains", "count", &C::grains, &GrainSpec::count, "grains",
                         Range{0, 1e8, false, false},
                         "number of grains; 0 = from the fill height at the paper's packing"));
    k.push_back(make_key("contact", "stiffness", &C::contact, &ContactSpec::stiffness, "m g / d",
                         positive(), "normal spring k_n, m the mean grain mass"));
    k.push_back(make_key("contact", "restitution", &C::contact, &ContactSpec::restitution, "1",
                         open_closed(0, 1), "normal restitution e_p between grains"));
    k.push_back(make_key("contact", "friction", &C::contact, &ContactSpec::friction, "1",
                         non_negative(), "Coulomb friction mu_p between grains"));
    k.push_back(make_key("contact", "wall_restitution", &C::contact, &ContactSpec::wall_restitution,
                         "1", open_closed(0, 1), "normal restitution e_w grain-wall"));
    k.push_back(make_key("contact", "wall_friction", &C::contact, &ContactSpec::wall_friction, "1",
                         non_negative(), "Coulomb friction mu_w grain-wall"));
    k.push_back(make_key("contact", "tangential_damping_ratio", &C::contact,
                         &ContactSpec::tangential_damping_ratio, "1", non_negative(),
                         "eta_t / eta_n of the tangential dashpot (no tangential spring)"));
    k.push_back(make_key("contact", "wall_tangential_damping_ratio", &C::contact,
                         &ContactSpec::wall_tangential_damping_ratio, "1", Range{0, kInf, false, true, -1},
                         "eta_t / eta_n of grain-wall contacts; -1 = contact.tangential_damping_ratio"));
    k.push_back(make_key("contact", "clip_attraction", &C::contact, &ContactSpec::clip_attraction,
                         "", Range{}, "clip the normal force at zero (no cohesion)"));
    k.push_back(make_key("dem", "dt", &C::dem, &DemSpec::dt, "sqrt(d/g)", positive(),
                         "time step; at most t_c/10 of the shortest contact"));
    k.push_back(make_key("dem", "runs", &C::dem, &DemSpec::runs, "runs", Range{1, 1e6, false, false},
                         "independent runs, each from its own seeded initial configuration"));
    k.push_back(make_key("dem", "seed", &C::dem, &DemSpec::seed, "", Range{0, 9.2e18, false, false},
                         "base seed; run r is seeded from (seed, r)"));
    k.push_back(make_key("dem", "settle_time", &C::dem, &DemSpec::settle_time, "sqrt(d/g)",
                         positive(), "longest settling time with the orifice closed"));
    k.push_back(make_key("dem", "settle_energy", &C::dem, &DemSpec::settle_energy, "m g d",
                         positive(), "settled when the kinetic energy per grain is below this"));
    k.push_back(make_key("dem", "transient_time", &C::dem, &DemSpec::transient_time, "sqrt(d/g)",
                         non_negative(), "discharge after opening, before measuring"));
    k.push_back(make_key("dem", "average_time", &C::dem, &DemSpec::average_time, "sqrt(d/g)",
                         positive(), "length of the measured steady window"));
    k.push_back(make_key("dem", "sample_interval", &C::dem, &DemSpec::sample_interval, "sqrt(d/g)",
                         positive(), "time between samples of the fields"));
    k.push_back(make_key("dem", "block_time", &C::dem, &DemSpec::block_time, "sqrt(d/g)",
                         positive(), "block length of the block-averaged standard errors"));
    k.push_back(make_key("dem", "skin", &C::dem, &DemSpec::skin, "d", Range{0, 2, true, false},
                         "Verlet-list skin"));
    k.push_back(make_key("dem", "checkpoint_interval", &C::dem, &DemSpec::checkpoint_interval, "s",
                         non_negative(), "wall-clock seconds between checkpoints; 0 = on signal only"));
    k.push_back(make_key("coarse_graining", "width", &C::coarse_graining, &CoarseGrainingSpec::width,
                         "d", positive(), "side w of the square Heaviside cells and of the output grid's cells"));
    k.push_back(make_key("coarse_graining", "kernel", &C::coarse_graining, &CoarseGrainingSpec::kernel,
                         "", Range{},
                         "how grains are spread over the grid: the paper's Heaviside cells, or a smooth "
                         "kernel at the cell centres (gradients from its derivative)",
                         {"heaviside", "lucy", "gaussian"}));
    k.push_back(make_key("coarse_graining", "lucy_cutoff", &C::coarse_graining,
                         &CoarseGrainingSpec::lucy_cutoff, "d", positive(),
                         "kernel = lucy: support radius c of W = 5/(pi c^2) (1 + 3 r/c) (1 - r/c)^3"));
    k.push_back(make_key("coarse_graining", "gaussian_sigma", &C::coarse_graining,
                         &CoarseGrainingSpec::gaussian_sigma, "d", positive(),
                         "kernel = gaussian: standard deviation sigma"));
    k.push_back(make_key("coarse_graining", "gaussian_cutoff", &C::coarse_graining,
                         &CoarseGrainingSpec::gaussian_cutoff, "sigma", Range{1, kInf, false, true},
                         "kernel = gaussian: support radius in units of sigma (shifted to 0 there, "
                         "renormalised)"));
    k.push_back(make_key("coarse_graining", "critical_gradient", &C::coarse_graining,
                         &CoarseGrainingSpec::critical_gradient, "sqrt(g/d)", positive(),
                         "|dv_y/dy| that defines the transition point y_t"));
    k.push_back(make_key("rheology", "mu_s", &C::rheology, &RheologySpec::mu_s, "1", positive(),
                         "static friction coefficient of mu(I)"));
    k.push_back(make_key("rheology", "mu_2", &C::rheology, &RheologySpec::mu_2, "1", positive(),
                         "limiting friction coefficient of mu(I) at large I"));
    k.push_back(make_key("rheology", "I0", &C::rheology, &RheologySpec::I0, "1", positive(),
                         "inertial number scale of mu(I)"));
    k.push_back(make_key("rheology", "eta_min", &C::rheology, &RheologySpec::eta_min,
                         "rho d sqrt(g d)", positive(), "lower clamp of the effective viscosity"));
    k.push_back(make_key("rheology", "eta_max", &C::rheology, &RheologySpec::eta_max,
                         "rho d sqrt(g d)", positive(), "upper clamp of the effective viscosity"));
    k.push_back(make_key("rheology", "p_min", &C::rheology, &RheologySpec::p_min, "rho g d",
                         non_negative(), "pressure floor used in I and eta"));
    k.push_back(make_key("rheology", "regularisation", &C::rheology, &RheologySpec::regularisation,
                         "", Range{}, "viscosity regularisation", {"clamp", "barker_gray"}));
    k.push_back(make_key("rheology", "barker_gray_alpha", &C::rheology,
                         &RheologySpec::barker_gray_alpha, "1", positive(),
                         "alpha of the Barker-Gray partial regularisation"));
    k.push_back(make_key("rheology", "model", &C::rheology, &RheologySpec::model, "", Range{},
                         "continuum rheology model (docs/physics.md section 11)",
                         rheology_model_names()));
    k.push_back(make_key("rheology", "phi_max", &C::rheology, &RheologySpec::phi_max, "1",
                         open_closed(0, 1), "mu_of_I_phi_of_I, mu_of_I_dilatancy: packing fraction Phi(0) of slow flow"));
    k.push_back(make_key("rheology", "phi_min", &C::rheology, &RheologySpec::phi_min, "1",
                         open_closed(0, 1),
                         "mu_of_I_phi_of_I, mu_of_I_dilatancy: packing fraction Phi(inf); below phi_max"));
    k.push_back(make_key("rheology", "I_phi", &C::rheology, &RheologySpec::I_phi, "1", positive(),
                         "mu_of_I_phi_of_I, mu_of_I_dilatancy: inertial number scale of Phi(I)"));
    k.push_back(make_key("rheology", "dilatancy_K", &C::rheology, &RheologySpec::dilatancy_K, "1", positive(),
                         "mu_of_I_dilatancy: K of the dilatancy rate law div u = K gammadot (phi - Phi(I))"));
    k.push_back(make_key("rheology", "bulk_friction", &C::rheology, &RheologySpec::bulk_friction,
                         "1", non_negative(),
                         "mu_of_I_phi_of_I: bulk friction mu_b, zeta = mu_b p / gammadot; "
                         "above 2 (1 - min mu)"));
    k.push_back(make_key("rheology", "nonlocal_A", &C::rheology, &RheologySpec::nonlocal_A, "1",
                         positive(), "nonlocal: amplitude A of xi = A d / sqrt(|mu - mu_s|)"));
    k.push_back(make_key("rheology", "nonlocal_b", &C::rheology, &RheologySpec::nonlocal_b, "1",
                         non_negative(),
                         "nonlocal: slope b of the local law mu = mu_s + b I; 0 = (mu_2 - mu_s) / I0"));
    k.push_back(make_key("rheology", "nonlocal_xi_max", &C::rheology,
                         &RheologySpec::nonlocal_xi_max, "d", positive(),
                         "nonlocal: cap on the cooperativity length xi near mu = mu_s"));
    k.push_back(make_key("rheology", "fluidity_boundary", &C::rheology,
                         &RheologySpec::fluidity_boundary, "", Range{},
                         "nonlocal: fluidity condition at the top and the orifice (walls: zero gradient)",
                         {"neumann", "local"}));
    k.push_back(make_key("continuum", "cell_size", &C::continuum, &ContinuumSpec::cell_size, "d",
                         positive(), "finite-volume cell side"));
    k.push_back(make_key("continuum", "wall", &C::continuum, &ContinuumSpec::wall, "", Range{},
                         "wall condition (continuum/wall_law.hpp)",
                         {"no_slip", "friction", "rate_dependent"}));
    k.push_back(make_key("continuum", "wall_slip_velocity", &C::continuum,
                         &ContinuumSpec::wall_slip_velocity, "sqrt(g d)", positive(),
                         "u_c of the rate-dependent wall, tau_w = mu_w sigma_n (1 - exp(-u_slip / u_c))"));
    k.push_back(make_key("continuum", "wall_friction_limit", &C::continuum,
                         &ContinuumSpec::wall_friction_limit, "1", non_negative(),
                         "mu_w of the friction and rate-dependent walls; 0 = contact.wall_friction"));
    k.push_back(make_key("continuum", "bulk_density", &C::continuum, &ContinuumSpec::bulk_density,
                         "rho", Range{0, 1, false, false},
                         "bulk density rho_b / rho; 0 = the DEM's bulk packing fraction"));
    k.push_back(make_key("continuum", "steady_tolerance", &C::continuum,
                         &ContinuumSpec::steady_tolerance, "1 / sqrt(d/g)", positive(),
                         "steady when the relative change of the flow rate per unit time is below"));
    k.push_back(make_key("continuum", "t_max", &C::continuum, &ContinuumSpec::t_max, "sqrt(d/g)",
                         positive(), "longest integration time"));
    k.push_back(make_key("continuum", "cfl", &C::continuum, &ContinuumSpec::cfl, "1",
                         open_closed(0, 1), "advective Courant number of the time step"));
    k.push_back(make_key("continuum", "solver", &C::continuum, &ContinuumSpec::solver, "", Range{},
                         "steady: Picard iteration on the steady equations; transient: time stepping "
                         "to the steady state", {"steady", "transient"}));
    k.push_back(make_key("continuum", "picard_tolerance", &C::continuum, &ContinuumSpec::picard_tolerance,
                         "1", Range{0, 1, true, true},
                         "steady solver: converged when max|du| / max|u| per iteration is below this"));
    k.push_back(make_key("continuum", "grid_error", &C::continuum, &ContinuumSpec::grid_error, "", Range{},
                         "also solve at twice the cell size; |q(h) - q(2h)| is the discretisation error "
                         "of m_f, y_t0 and the base stresses (continuum/grid_error.hpp)"));
    return k;
  }();
  return keys;
}

const KeyDef* find_key(const std::string& section, const std::string& key) {
  for (const auto& k : schema())
    if (k.info.section == section && k.info.key == key) return &k;
  return nullptr;
}

bool section_known(const std::string& section) {
  for (const auto& k : schema())
    if (k.info.section == section) return true;
  return section == "case" || section == "continuum.petsc";
}

// Converts a TOML node to the key's type; integers are accepted where reals are expected.
Value to_value(const KeyDef& def, const toml::node& node, const std::string& origin,
               const std::string& full) {
  const std::string& type = def.info.type;
  auto fail = [&](const std::string& got) -> Value {
    throw CaseError(origin, full, "expected a " + type + ", got " + got);
  };
  std::string got = "a " + std::string(node.is_string() ? "string" : node.is_boolean() ? "boolean"
                                        : node.is_integer() ? "integer" : node.is_floating_point()
                                        ? "real" : node.is_table() ? "table" : node.is_array()
                                        ? "array" : "date/time");
  if (type == "real") {
    if (auto d = node.value_exact<double>()) return *d;
    if (auto i = node.value_exact<std::int64_t>()) return static_cast<double>(*i);
    return fail(got);
  }
  if (type == "integer") {
    if (auto i = node.value_exact<std::int64_t>()) return *i;
    return fail(got);
  }
  if (type == "boolean") {
    if (auto b = node.value_exact<bool>()) return *b;
    return fail(got);
  }
  if (auto s = node.value_exact<std::string>()) return *s;
  return fail(got);
}

void check_range(const KeyDef& def, const Value& v, const std::string& origin,
                 const std::string& full) {
  if (const double* d = std::get_if<double>(&v)) {
    if (!def.range.contains(*d))
      throw CaseError(origin, full, "value " + value_text(v) + " is outside the allowed range " +
                                        def.range.text());
  } else if (const auto* i = std::get_if<std::int64_t>(&v)) {
    if (!def.range.contains(static_cast<double>(*i)))
      throw CaseError(origin, full, "value " + value_text(v) + " is outside the allowed range " +
                                        def.range.text());
  } else if (const auto* s = std::get_if<std::string>(&v); s && !def.choices.empty()) {
    bool ok = false;
    for (const auto& c : def.choices) ok = ok || c == *s;
    if (!ok) throw CaseError(origin, full, "value " + value_text(v) + " is not one of " + def.info.range);
  }
}

std::string petsc_value_text(const toml::node& node) {
  if (auto s = node.value_exact<std::string>()) return *s;
  if (auto b = node.value_exact<bool>()) return *b ? "true" : "false";
  if (auto i = node.value_exact<std::int64_t>()) return std::to_string(*i);
  if (auto d = node.value_exact<double>()) return shortest_decimal(*d);
  return {};
}

void apply_table(Case& c, const toml::table& root, const std::string& origin) {
  for (const auto& [sec_key, sec_node] : root) {
    const std::string section(sec_key.str());
    const auto* table = sec_node.as_table();
    if (!table || !section_known(section))
      throw CaseError(origin, section, table ? "unknown section" : "top-level keys are not allowed; "
                                                                   "put it in a [section]");
    for (const auto& [key_node, node] : *table) {
      const std::string key(key_node.str());
      const std::string full = section + "." + key;
      if (section == "continuum" && key == "petsc") {
        const auto* opts = node.as_table();
        if (!opts) throw CaseError(origin, full, "expected a table of PETSc options");
        for (const auto& [opt, val] : *opts) {
          const std::string text = petsc_value_text(val);
          if (text.empty() && !val.is_string())
            throw CaseError(origin, full + "." + std::string(opt.str()),
                            "expected a string, number or boolean PETSc option value");
          c.petsc_options[std::string(opt.str())] = text;
        }
        continue;
      }
      if (section == "case") {
        auto s = node.value_exact<std::string>();
        if (key != "name" && key != "description")
          throw CaseError(origin, full, "unknown key (allowed: case.name, case.description)");
        if (!s) throw CaseError(origin, full, "expected a string");
        (key == "name" ? c.name : c.description) = *s;
        continue;
      }
      const KeyDef* def = find_key(section, key);
      if (!def) throw CaseError(origin, full, "unknown key in section [" + section + "]");
      const Value v = to_value(*def, node, origin, full);
      check_range(*def, v, origin, full);
      def->set(c, v);
    }
  }
}

// "section.key=value": the value is parsed as TOML; a bare word that is not TOML is a string.
toml::table override_table(const std::string& text) {
  const auto eq = text.find('=');
  const auto dot = eq == std::string::npos ? std::string::npos : text.rfind('.', eq);
  if (eq == std::string::npos || dot == std::string::npos || dot == 0 || dot + 1 == eq)
    throw CaseError("--set", text, "expected section.key=value");
  const std::string header = "[" + text.substr(0, dot) + "]\n" + text.substr(dot + 1, eq - dot - 1);
  const std::string value = text.substr(eq + 1);
  try {
    return toml::parse(header + " = " + value);
  } catch (const toml::parse_error&) {
  }
  std::string quoted;
  for (char ch : value) quoted += (ch == '"' || ch == '\\') ? std::string("\\") + ch : std::string(1, ch);
  try {
    return toml::parse(header + " = \"" + quoted + "\"");
  } catch (const toml::parse_error& e) {
    throw CaseError("--set", text, "cannot parse: " + std::string(e.description()));
  }
}

void validate_cross_fields(const Case& c, const std::string& origin) {
  if (c.silo.orifice >= c.silo.width)
    throw CaseError(origin, "silo.orifice", "orifice " + std::to_string(c.silo.orifice) +
                                                " must be narrower than the silo width " +
                                                std::to_string(c.silo.width));
  const double dmax = 1 + c.grains.polydispersity;
  if (c.silo.orifice > 0 && c.silo.orifice < 2 * dmax)
    throw CaseError(origin, "silo.orifice",
                    "an open orifice must pass the largest grain: allowed range [" +
                        std::to_string(2 * dmax) + ", width) or 0 (closed)");
  if (c.silo.width < 4 * dmax)
    throw CaseError(origin, "silo.width", "the silo must be at least 4 grain diameters wide");
  if (c.rheology.mu_2 <= c.rheology.mu_s)
    throw CaseError(origin, "rheology.mu_2", "mu_2 must exceed mu_s (" +
                                                 std::to_string(c.rheology.mu_s) + ")");
  if (c.rheology.eta_max <= c.rheology.eta_min)
    throw CaseError(origin, "rheology.eta_max", "eta_max must exceed eta_min");
  if (c.dem.block_time > c.dem.average_time)
    throw CaseError(origin, "dem.block_time", "a block cannot be longer than dem.average_time (" +
                                                  std::to_string(c.dem.average_time) + ")");
  if (c.dem.sample_interval > c.dem.average_time)
    throw CaseError(origin, "dem.sample_interval",
                    "the sample interval cannot exceed dem.average_time");
}

}  // namespace

toml::table parse_toml_input(const std::string& text, const std::string& origin) {
  try {
    return toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream where;
    where << "line " << e.source().begin.line << ", column " << e.source().begin.column;
    throw CaseError(origin, where.str(), "TOML syntax error: " + std::string(e.description()));
  }
}

namespace {

// {"section.key": value} as the TOML tables of a case file.
toml::table values_table(const nlohmann::json& values, const std::string& origin) {
  toml::table root;
  for (const auto& [key, v] : values.items()) {
    const auto dot = key.rfind('.');
    if (dot == std::string::npos) throw CaseError(origin, key, "expected section.key");
    const std::string section = key.substr(0, dot), name = key.substr(dot + 1);
    if (!root.contains(section)) root.insert(section, toml::table{});
    auto* t = root.get(section)->as_table();
    if (v.is_boolean()) t->insert_or_assign(name, v.get<bool>());
    else if (v.is_number_integer()) t->insert_or_assign(name, v.get<std::int64_t>());
    else if (v.is_number()) t->insert_or_assign(name, v.get<double>());
    else if (v.is_string()) t->insert_or_assign(name, v.get<std::string>());
    else throw CaseError(origin, key, "expected a number, string or boolean, got " + v.dump());
  }
  return root;
}


// Takes `rheology.from` out of `table` (it is not a key of the case as run); returns its value,
// empty when absent. A value that is not a non-empty string is a CaseError.
std::string take_rheology_from(toml::table& table, const std::string& origin) {
  auto* rheology = table["rheology"].as_table();
  if (!rheology || !rheology->contains("from")) return {};
  const auto path = (*rheology)["from"].value_exact<std::string>();
  if (!path || path->empty())
    throw CaseError(origin, "rheology.from", "expected the path of a calibration's rheology.toml (a string)");
  rheology->erase("from");
  return *path;
}

}  // namespace

Case parse_case(const std::string& toml_text, const std::string& origin,
                const std::vector<std::string>& overrides) {
  Case c;
  toml::table root = parse_toml_input(toml_text, origin);
  std::vector<toml::table> set_tables;
  for (const auto& o : overrides) set_tables.push_back(override_table(o));
  // [rheology] from: the named file's keys are applied first, so that the case file's own keys and
  // then --set win over them (a case names a calibration and adjusts it). A relative path is the
  // case file's neighbour; one given with --set is relative to the current directory.
  std::string from = take_rheology_from(root, origin);
  std::filesystem::path from_path = std::filesystem::path(origin).parent_path() / from;
  std::string from_origin = origin;
  for (std::size_t k = 0; k < overrides.size(); ++k)
    if (std::string f = take_rheology_from(set_tables[k], "--set " + overrides[k]); !f.empty()) {
      from = f;
      from_path = f;
      from_origin = "--set " + overrides[k];
    }
  if (!from.empty()) {
    // Only the final case must satisfy the cross-key rules: the case's own keys may complete it.
    apply_table(c, values_table(read_rheology_block(from_path, from_origin), from_path.string()), from_path.string());
    c.rheology_from = std::filesystem::absolute(from_path).lexically_normal().string();
  }
  apply_table(c, root, origin);
  for (std::size_t k = 0; k < overrides.size(); ++k) apply_table(c, set_tables[k], "--set " + overrides[k]);
  validate_cross_fields(c, origin);
  c.source_path = origin;
  if (c.name.empty()) c.name = std::filesystem::path(origin).stem().string();
  return c;
}

std::string read_input_file(const std::filesystem::path& file, const std::string& what) {
  std::ifstream in(file);
  if (!in) throw CaseError(file.string(), "(file)", "cannot open the " + what);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

Case load_case(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  return parse_case(read_input_file(file, "case file"), file.string(), overrides);
}

nlohmann::json case_to_json(const Case& c) {
  nlohmann::json j;
  j["case"]["name"] = c.name;
  j["case"]["description"] = c.description;
  j["case"]["source"] = c.source_path;
  for (const auto& k : schema()) {
    auto& slot = j[k.info.section][k.info.key];
    std::visit([&](const auto& x) { slot = x; }, k.get(c));
  }
  for (const auto& [opt, val] : c.petsc_options) j["continuum"]["petsc"][opt] = val;
  return j;
}

namespace {

// One TOML value: floats as the shortest decimal that reads back to the same double (toml++'s
// own printer writes 17 significant digits: 0.40000000000000002), the rest as toml++ writes them.
std::string toml_value_text(const toml::node& node) {
  if (const auto d = node.value_exact<double>()) return toml_float(*d);
  std::ostringstream s;
  node.visit([&](const auto& v) { s << v; });
  return s.str();
}

// A bare key when it is one (letters, digits, '_' and '-'), else a quoted one.
std::string toml_key_text(std::string_view key) {
  const bool bare = !key.empty() && key.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                                          "0123456789_-") == std::string_view::npos;
  if (bare) return std::string(key);
  std::ostringstream s;
  s << toml::value<std::string>(std::string(key));
  return s.str();
}

void write_toml_table(std::ostringstream& out, const toml::table& table, const std::string& name) {
  out << "[" << name << "]\n";
  for (const auto& [key, node] : table)
    if (!node.is_table()) out << toml_key_text(key.str()) << " = " << toml_value_text(node) << "\n";
  for (const auto& [key, node] : table)
    if (const auto* sub = node.as_table()) {
      out << "\n";
      write_toml_table(out, *sub, name + "." + std::string(key.str()));
    }
}

}  // namespace

std::string case_to_toml(const Case& c) {
  toml::table root;
  toml::table meta{{"name", c.name}, {"description", c.description}};
  root.insert("case", meta);
  for (const auto& k : schema()) {
    if (!root.contains(k.info.section)) root.insert(k.info.section, toml::table{});
    auto* sec = root.get(k.info.section)->as_table();
    std::visit([&](const auto& x) { sec->insert(k.info.key, x); }, k.get(c));
  }
  if (!c.petsc_options.empty()) {
    toml::table petsc;
    for (const auto& [opt, val] : c.petsc_options) petsc.insert(opt, val);
    root.get("continuum")->as_table()->insert("petsc", petsc);
  }
  std::ostringstream s;
  bool first = true;
  for (const auto& [key, node] : root) {
    if (!first) s << "\n";
    first = false;
    write_toml_table(s, *node.as_table(), std::string(key.str()));
  }
  return s.str() + "\n";
}

std::string case_settings_text(const Case& c) {
  static const Case defaults = parse_case("", "defaults");
  std::string out;
  for (const auto& k : schema()) {
    const Value v = k.get(c);
    if (v == k.get(defaults)) continue;
    // Reals as the shortest decimal that reads back to the same double (value_text rounds to 6 digits).
    const std::string text = std::holds_alternative<double>(v) ? shortest_decimal(std::get<double>(v)) : value_text(v);
    out += k.info.section + "." + k.info.key + " = " + text + "\n";
  }
  for (const auto& [opt, val] : c.petsc_options) out += "continuum.petsc." + opt + " = \"" + val + "\"\n";
  return out;
}

bool same_case_text(const std::string& toml_text, const Case& c) {
  try {
    return case_to_toml(parse_case(toml_text, c.source_path)) == case_to_toml(c);
  } catch (const CaseError&) {
    return false;
  }
}


void apply_case_values(Case& c, const nlohmann::json& values, const std::string& origin) {
  apply_table(c, values_table(values, origin), origin);
  validate_cross_fields(c, origin);
}

nlohmann::json checked_case_value(const std::string& key, const std::string& value_toml,
                                  const std::string& origin, const std::string& where) {
  const auto dot = key.rfind('.');
  const KeyDef* def = dot == std::string::npos ? nullptr : find_key(key.substr(0, dot), key.substr(dot + 1));
  if (!def)
    throw CaseError(origin, where, "'" + key + "' is not a case key (`siloflow keys` lists them)");
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value_toml);
  } catch (const toml::parse_error& e) {
    throw CaseError(origin, where, key + " = " + value_toml + ": " + std::string(e.description()));
  }
  // The schema's own checks, their messages prefixed so that the key and the value are both named
  // (a type error alone would say only "expected a real, got a string").
  try {
    const Value v = to_value(*def, *parsed.get("v"), origin, key);
    check_range(*def, v, origin, key);
    nlohmann::json out;
    std::visit([&](const auto& x) { out = x; }, v);
    return out;
  } catch (const CaseError& e) {
    const std::string prefix = origin + ": key '" + key + "': ";
    const std::string what = e.what();
    const std::string reason = what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what;
    throw CaseError(origin, where, key + " = " + value_toml + ": " + reason);
  }
}

const std::vector<CaseKeyInfo>& case_schema() {
  static const std::vector<CaseKeyInfo> infos = [] {
    std::vector<CaseKeyInfo> v;
    for (const auto& k : schema()) v.push_back(k.info);
    // rheology.from is read before the other keys and is no member of the case as run (parse_case),
    // so it is documented here, after the last rheology key, rather than in schema().
    auto last_rheology = v.begin();
    for (auto it = v.begin(); it != v.end(); ++it)
      if (it->section == "rheology") last_rheology = it;
    v.insert(last_rheology + 1, CaseKeyInfo{"rheology", "from", "string", "", "\"\"", "a path",
                                            "a calibration's [rheology] block (DIR/calibration/MODEL, or its "
                                            "rheology.toml) applied under this file's own keys"});
    return v;
  }();
  return infos;
}

}  // namespace silo
