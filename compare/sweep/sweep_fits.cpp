// Sweep fits: Beverloo per fill height, Janssen per orifice, velocity-scaling collapse at one fill
// height, each on the DEM and on the continuum (physics.md section 4; docs/outputs.md 6.1).
#include "compare/sweep/sweep_fits.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <stdexcept>

#include "compare/fields/derived_fields.hpp"
#include "compare/fields/field_io.hpp"
#include "compare/fields/silo_analysis.hpp"
#include "compare/fits/fits.hpp"
#include "compare/io/json_file.hpp"
#include "compare/io/provenance.hpp"
#include "compare/side_by_side.hpp"

namespace silo {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kSides[] = {"dem", "continuum", "continuum_calibrated"};

double number(const nlohmann::json& j, const std::string& key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return kNaN;
  return j[key].get<double>();
}

nlohmann::json num(double v) { return number_or_null(v); }

nlohmann::json value_err(const FitParameter& p) {
  return {{"value", num(p.value)}, {"stderr", num(p.error)}};
}
const nlohmann::json kNullValue = {{"value", nullptr}, {"stderr", nullptr}};

template <class Point>  // SweepPointResult, const or not
auto& side_of(Point& p, const std::string& side) {
  return side == "dem" ? p.dem : side == "continuum" ? p.continuum : p.continuum_calibrated;
}

void column(const std::vector<NamedTable>& tables, const std::string& table, const std::string& name,
            std::vector<double>& out) {
  out.clear();
  for (const auto& t : tables)
    if (t.name == table)
      for (std::size_t k = 0; k < t.column_names.size(); ++k)
        if (t.column_names[k] == name) out = t.columns[k];
}

// The transition profile of one side: the stored table when there is one, else recomputed from the
// fields (the continuum's fields.h5 carries no transition table).
void read_profiles(const std::filesystem::path& h5, SweepSide& side, double orifice, double fill_height,
                   double width, double critical) {
  if (!std::filesystem::exists(h5)) return;
  std::vector<NamedTable> tables;
  FieldSet fs = read_fields_h5(h5, nullptr, &tables);
  column(tables, "transition", "x", side.x);
  column(tables, "transition", "y_t", side.y_t);
  column(tables, "transition", "v_y_at_y_t", side.v_y_at_y_t);
  column(tables, "transition", "v_y_outlet", side.v_y_outlet);
  if (!side.x.empty() && side.v_y_at_y_t.size() == side.x.size() &&
      side.v_y_outlet.size() == side.x.size())
    return;
  if (!fs.has("vx") || !fs.has("vy")) return;
  add_derived_fields(fs);
  const std::vector<double> base(fs.grid.nx, kNaN);  // the base profile is not needed here
  const SiloAnalysis a = analyse_silo(fs, base, SiloShape{width, orifice, fill_height}, critical);
  side.x = a.transition.x;
  side.y_t = a.transition.y_t;
  side.v_y_at_y_t = a.vy_at_transition;
  side.v_y_outlet = a.vy_outlet;
}

// Groups of point indices with equal `key` value (fill height or orifice), in first-seen order.
template <class Key>
std::vector<std::pair<double, std::vector<std::size_t>>> group_by(const std::vector<SweepPointResult>& pts,
                                                                  Key key) {
  std::vector<std::pair<double, std::vector<std::size_t>>> groups;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double v = key(pts[i]);
    auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first == v; });
    if (it == groups.end()) groups.push_back({v, {i}});
    else it->second.push_back(i);
  }
  return groups;
}

// Measurement errors for a weighted fit: all finite and positive, else none (unweighted, the
// covariance scaled by chi2/dof; least_squares.hpp).
std::vector<double> usable_sigma(const std::vector<double>& sigma) {
  for (double s : sigma)
    if (!(std::isfinite(s) && s > 0)) return {};
  return sigma;
}

double mean_of(const std::vector<double>& v) {
  double s = 0;
  std::size_t n = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      s += x;
      ++n;
    }
  return n ? s / static_cast<double>(n) : kNaN;
}

// The standard error of mean_of: the sample standard deviation over sqrt(n) of the finite values,
// NaN for fewer than two. For y_t0 over fill heights it holds the noise and any trend with H (the
// paper's y_t0 is independent of H), the same rule on the DEM and the deterministic continuum.
double stderr_of_mean(const std::vector<double>& v) {
  const double m = mean_of(v);
  double ss = 0;
  std::size_t n = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      ss += (x - m) * (x - m);
      ++n;
    }
  return n < 2 ? kNaN : std::sqrt(ss / static_cast<double>(n - 1) / static_cast<double>(n));
}

void put_status(nlohmann::json& e, const FitStatus& st) {
  e["n_points"] = st.n_points;
  e["chi2"] = num(st.chi2);
  e["dof"] = st.dof;
  e["weighted"] = st.weighted;
  e["converged"] = st.converged;
  if (!st.converged) e["reason"] = "the fit did not converge: " + st.message;
}

// ---- Beverloo: m_f = C' phi0 (D - k)^(3/2), one fit per fill height over its orifices -----------
nlohmann::json beverloo_side(const std::vector<SweepPointResult>& pts, const std::string& side) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [H, idx] : group_by(pts, [](const auto& p) { return p.fill_height; })) {
    std::vector<double> D, m, sigma, phi0;
    for (std::size_t i : idx) {
      const SweepSide& s = side_of(pts[i], side);
      const double mf = s.present ? number(s.summary, "mass_flow_rate") : kNaN;
      if (!std::isfinite(mf)) continue;
      D.push_back(pts[i].orifice);
      m.push_back(mf);
      sigma.push_back(number(s.summary, "mass_flow_rate_stderr"));
      // phi0 of Beverloo: the DEM's settled packing; the continuum's is its bulk density.
      phi0.push_back(number(s.summary, side == "dem" ? "phi0" : "bulk_density"));
    }
    nlohmann::json e = {{"fill_height", H}, {"orifices", D}, {"n_points", D.size()}};
    const double phi = mean_of(phi0);
    e["phi0"] = num(phi);
    e["C_prime"] = kNullValue;
    e["k"] = kNullValue;
    if (D.size() < kMinFitPoints) {
      e["reason"] = "needs at least " + std::to_string(kMinFitPoints) + " orifices with a flow rate, has " +
                    std::to_string(D.size());
    } else if (!std::isfinite(phi)) {
      e["reason"] = side == "dem" ? "no phi0 in the DEM summaries" : "no bulk_density in the continuum summaries";
    } else {
      try {
        const auto w = usable_sigma(sigma);
        const BeverlooFit f = fit_beverloo(D, m, w, phi);
        e["C_prime"] = value_err(f.C);
        e["k"] = value_err(f.k);
        e["correlation"] = num(f.correlation);
        put_status(e, f.status);
      } catch (const std::exception& ex) {
        e["reason"] = std::string("fit failed: ") + ex.what();
      }
    }
    out.push_back(e);
  }
  return out;
}

// ---- Janssen: sigma_yy(z) = gamma W/(2 mu_w K)(1 - exp(-2 mu_w K z/W)), one fit per orifice -------
nlohmann::json janssen_part(const std::vector<double>& depth, const std::vector<double>& stress,
                            const std::vector<double>& sigma, double gamma, double W, double mu_w) {
  std::vector<double> z, s, e;
  for (std::size_t k = 0; k < depth.size(); ++k)
    if (std::isfinite(depth[k]) && depth[k] > 0 && std::isfinite(stress[k])) {
      z.push_back(depth[k]);
      s.push_back(stress[k]);
      e.push_back(sigma[k]);
    }
  nlohmann::json out = {{"K", kNullValue}, {"depths", z}, {"n_points", z.size()}};
  if (z.size() < kMinFitPoints) {
    out["reason"] = "needs at least " + std::to_string(kMinFitPoints) + " fill heights with a stress, has " +
                    std::to_string(z.size());
    return out;
  }
  try {
    const JanssenFit f = fit_janssen(z, s, gamma, W, mu_w, usable_sigma(e));
    out["K"] = value_err(f.K);
    put_status(out, f.status);
  } catch (const std::exception& ex) {
    out["reason"] = std::string("fit failed: ") + ex.what();
  }
  return out;
}

// The fitted law against fill height for the report to draw (it evaluates no model itself):
// sigma_yy at depth H - offset on 200 fill heights from offset (depth 0) to 1.05 max(H); offset 0
// at the base, the mean y_t0 at the transition point (each point's own y_t0 enters the fit).
void add_janssen_curve(nlohmann::json& part, double offset, double H_max, double gamma, double W, double mu_w) {
  const double K = part.contains("K") && part["K"].is_object() ? number(part["K"], "value") : kNaN;
  if (!std::isfinite(K) || !std::isfinite(offset) || !(H_max > offset)) return;
  constexpr int kPoints = 200;
  nlohmann::json curve = {{"H", nlohmann::json::array()}, {"sigma_yy", nlohmann::json::array()}};
  for (int k = 0; k < kPoints; ++k) {
    const double H = offset + (1.05 * H_max - offset) * k / (kPoints - 1);
    curve["H"].push_back(H);
    curve["sigma_yy"].push_back(num(janssen_stress(H - offset, K, gamma, W, mu_w)));
  }
  part["curve"] = curve;
}

nlohmann::json janssen_side(const std::vector<SweepPointResult>& pts, const std::string& side) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [D, idx] : group_by(pts, [](const auto& p) { return p.orifice; })) {
    std::vector<double> H, base, base_err, depth_t, trans, trans_err, phi, yt;
    double W = kNaN, mu_w = kNaN;
    for (std::size_t i : idx) {
      const SweepSide& s = side_of(pts[i], side);
      if (!s.present) continue;
      W = pts[i].width;
      mu_w = pts[i].wall_friction;
      const double y_t0 = number(s.summary, "y_t_axis");
      H.push_back(pts[i].fill_height);
      base.push_back(number(s.summary, "sigma_yy_base_mean"));
      base_err.push_back(number(s.summary, "sigma_yy_base_mean_stderr"));
      depth_t.push_back(pts[i].fill_height - y_t0);  // z = H - y_t0 at the transition point
      trans.push_back(number(s.summary, "sigma_yy_at_y_t_axis"));
      trans_err.push_back(number(s.summary, "sigma_yy_at_y_t_axis_stderr"));
      // gamma = rho phi g: the DEM's measured bulk packing; the continuum's own bulk density.
      phi.push_back(number(s.summary, side == "dem" ? "phi_bulk" : "bulk_density"));
      yt.push_back(y_t0);
    }
    if (H.empty()) continue;
    const double gamma = mean_of(phi);
    nlohmann::json e = {{"orifice", D}, {"fill_heights", H}, {"gamma", num(gamma)}, {"W", num(W)},
                        {"mu_w", num(mu_w)}, {"y_t0", num(mean_of(yt))},
                        {"y_t0_stderr", num(stderr_of_mean(yt))}};
    e["gamma_definition"] = side == "dem" ? "mean of the points' phi_bulk (rho g units)"
                                          : "the continuum's bulk_density (rho g units)";
    if (!std::isfinite(gamma)) {
      const std::string why = "no " + std::string(side == "dem" ? "phi_bulk" : "bulk_density") +
                              " in the summaries";
      e["base"] = {{"K", kNullValue}, {"reason", why}};
      e["transition"] = {{"K", kNullValue}, {"reason", why}};
    } else {
      e["base"] = janssen_part(H, base, base_err, gamma, W, mu_w);
      e["transition"] = janssen_part(depth_t, trans, trans_err, gamma, W, mu_w);
      const double H_max = *std::max_element(H.begin(), H.end());
      add_janssen_curve(e["base"], 0, H_max, gamma, W, mu_w);
      add_janssen_curve(e["transition"], mean_of(yt), H_max, gamma, W, mu_w);
    }
    out.push_back(e);
  }
  return out;
}

// ---- velocity scaling: collapse of v^t, v^o, Delta v over the orifices at one fill height ----------
nlohmann::json collapse_json(const std::vector<Curve>& curves, const std::vector<double>& scales) {
  try {
    const CollapseQuality q = collapse_quality(curves, scales);
    return {{"mean_relative_spread", num(q.mean_relative_spread)},
            {"max_relative_spread", num(q.max_relative_spread)},
            {"n_points", q.n_points}, {"x_min", q.x_min}, {"x_max", q.x_max}};
  } catch (const std::exception& ex) {
    return {{"mean_relative_spread", nullptr}, {"max_relative_spread", nullptr},
            {"reason", ex.what()}};
  }
}

// The fill height with the most orifices whose side has profiles (ties: nearest H = 250, the
// paper's), or NaN.
double scaling_fill_height(const std::vector<SweepPointResult>& pts, const std::string& side) {
  double best = kNaN;
  std::size_t most = 0;
  for (const auto& [H, idx] : group_by(pts, [](const auto& p) { return p.fill_height; })) {
    std::size_t n = 0;
    for (std::size_t i : idx) n += side_of(pts[i], side).x.empty() ? 0 : 1;
    if (n > most || (n == most && n > 0 && std::fabs(H - 250) < std::fabs(best - 250))) {
      most = n;
      best = H;
    }
  }
  return best;
}

nlohmann::json scaling_side(const std::vector<SweepPointResult>& pts, const std::string& side) {
  const double H0 = scaling_fill_height(pts, side);
  nlohmann::json e = {{"fill_height", num(H0)}};
  std::vector<Curve> vt, vo, dv;
  std::vector<double> sD, sY, one, D;
  for (const auto& p : pts) {
    const SweepSide& s = side_of(p, side);
    if (p.fill_height != H0 || s.x.empty()) continue;
    const double y_t0 = number(s.summary, "y_t_axis");
    Curve a, b, c;
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      const double t = std::fabs(s.v_y_at_y_t[k]), o = std::fabs(s.v_y_outlet[k]);
      a.x.push_back(s.x[k]);
      a.v.push_back(t);
      b.x.push_back(s.x[k]);
      b.v.push_back(o);
      c.x.push_back(s.x[k]);
      c.v.push_back(o - t);  // Delta v = |v^o| - |v^t| (physics.md section 4)
    }
    vt.push_back(std::move(a));
    vo.push_back(std::move(b));
    dv.push_back(std::move(c));
    sD.push_back(std::sqrt(p.orifice));                            // sqrt(g D), g = 1
    sY.push_back(y_t0 > 0 ? std::sqrt(y_t0) : kNaN);               // sqrt(g y_t0), the point's own
    one.push_back(1.0);
    D.push_back(p.orifice);
  }
  e["orifices"] = D;
  e["abscissa"] = "x [d] over the central domain |x| < D/2; compared over the common x range";
  if (vt.size() < 2) {
    e["reason"] = "needs at least 2 orifices with v_y profiles at one fill height, has " +
                  std::to_string(vt.size());
    return e;
  }
  for (const auto& [name, curves] : {std::pair<const char*, const std::vector<Curve>*>{"v_t", &vt},
                                     {"v_o", &vo}, {"delta_v", &dv}}) {
    e[name]["unscaled"] = collapse_json(*curves, one);
    e[name]["sqrt_gD"] = collapse_json(*curves, sD);
    e[name]["sqrt_gy_t"] = collapse_json(*curves, sY);
  }
  return e;
}

bool any_present(const std::vector<SweepPointResult>& pts, const std::string& side) {
  return std::any_of(pts.begin(), pts.end(), [&](const auto& p) { return side_of(p, side).present; });
}

}  // namespace

SweepPointResult load_sweep_point(const std::filesystem::path& point_dir, double orifice,
                                  double fill_height, double width, double wall_friction,
                                  double critical_gradient) {
  SweepPointResult p;
  p.orifice = orifice;
  p.fill_height = fill_height;
  p.width = width;
  p.wall_friction = wall_friction;
  for (const char* name : kSides) {
    SweepSide& s = side_of(p, name);
    const auto summary = point_dir / name / "summary.json";
    if (!std::filesystem::exists(summary)) continue;
    s.summary = read_json_file(summary);
    s.present = true;
    read_profiles(point_dir / name / "fields.h5", s, orifice, fill_height, width, critical_gradient);
  }
  return p;
}

namespace {

// The Beverloo, Janssen and velocity-scaling fits of one set of points into `fits`.
void add_fits(nlohmann::json& fits, const std::vector<SweepPointResult>& points) {
  for (const char* side : kSides) {
    if (!any_present(points, side)) continue;
    fits["beverloo"][side] = beverloo_side(points, side);
    fits["janssen"][side] = janssen_side(points, side);
    fits["velocity_scaling"][side] = scaling_side(points, side);
  }
}

}  // namespace

std::vector<std::pair<nlohmann::json, std::vector<std::size_t>>> sweep_groups(
    const std::vector<SweepPointResult>& points) {
  std::vector<std::pair<nlohmann::json, std::vector<std::size_t>>> groups;
  for (std::size_t i = 0; i < points.size(); ++i) {
    auto it = std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first == points[i].varied; });
    if (it == groups.end()) groups.push_back({points[i].varied, {i}});
    else it->second.push_back(i);
  }
  return groups;
}

nlohmann::json sweep_fits(const std::vector<SweepPointResult>& points) {
  nlohmann::json fits;
  const bool varied = std::any_of(points.begin(), points.end(), [](const auto& p) { return !p.varied.empty(); });
  if (!varied) {
    add_fits(fits, points);  // the layout of a sweep over D and H alone, as before [sweep.vary]
  } else {
    fits["groups"] = nlohmann::json::array();
    for (const auto& [values, idx] : sweep_groups(points)) {
      std::vector<SweepPointResult> members;
      nlohmann::json g = {{"varied", values}, {"points", nlohmann::json::array()}};
      for (std::size_t i : idx) {
        members.push_back(points[i]);
        g["points"].push_back(points[i].dir);
      }
      add_fits(g, members);
      fits["groups"].push_back(std::move(g));
    }
  }
  fits["definitions"] = {
      {"beverloo", "m_f = C' phi0 (D - k)^(3/2) per fill height; DEM weighted by mass_flow_rate_stderr, "
                   "phi0 the mean settled packing fraction; continuum unweighted, phi0 = bulk_density"},
      {"janssen", "sigma_yy = gamma W / (2 mu_w K) (1 - exp(-2 mu_w K z / W)) per orifice; base: "
                  "sigma_yy_base_mean at z = H; transition: sigma_yy_at_y_t_axis at z = H - y_t0 (each "
                  "point's own y_t0); W and mu_w (contact.wall_friction) from the case; curve: the "
                  "fitted law against H (transition: at depth H - the mean y_t0), for the figures"},
      {"velocity_scaling", "collapse_quality of |v_y(y_t(x))|, |v_y(outlet)| and their difference "
                           "over the orifices at one fill height, divided by sqrt(g D) and by "
                           "sqrt(g y_t0): mean and max relative spread, 0 = perfect collapse"},
      {"errors", "weighted fits (measurement errors given) keep the covariance as is; unweighted fits "
                 "scale it by chi2/dof"},
      {"y_t0", "janssen: the mean of the orifice's points' y_t_axis; y_t0_stderr its standard error, "
               "the sample standard deviation over the fill heights / sqrt(n)"},
      {"groups", "a sweep with [sweep.vary]: one entry per combination of varied values ('varied'), "
                 "with its points and the fits above over those points alone"},
      {"min_points", kMinFitPoints}};
  fits["provenance"] = provenance_json();
  // Most nulls carry their fit's "reason"; the others are means over points that have no value.
  explain_nulls(fits, {{"*_relative_spread", "every common abscissa of the curves has a zero mean value"},
                       {"*janssen.*.y_t0", "no point of this orifice has a y_t0 (see the points' summaries)"},
                       {"*janssen.*.y_t0_stderr", "fewer than two points of this orifice have a y_t0"},
                       {"*janssen.*.gamma", "no point of this orifice has a phi_bulk (DEM) or bulk_density (continuum)"},
                       {"*.correlation", "the fit's covariance gave no correlation"},
                       {"*.chi2", "the fit gave no residual sum"}});
  return fits;
}

namespace {

// j[key] if j is an object holding it, else null (const operator[] must not see missing keys).
nlohmann::json member(const nlohmann::json& j, const char* key) {
  return j.is_object() && j.contains(key) ? j[key] : nlohmann::json();
}

// (value, stderr) of a fits.json {"value", "stderr"} object.
std::pair<double, double> ve(const nlohmann::json& j) {
  return {number(j, "value"), number(j, "stderr")};
}

// The entry of `list` whose `key` equals v, or null.
nlohmann::json find_entry(const nlohmann::json& list, const char* key, double v) {
  if (!list.is_array()) return nullptr;
  for (const auto& e : list)
    if (number(e, key) == v) return e;
  return nullptr;
}

// Which fit stands for the sweep in the flat entries: the most points fitted on both sides, else
// (a DEM-only sweep) the most on the DEM; 0 when the DEM has no value.
std::size_t representative_score(const nlohmann::json& dem, const nlohmann::json& cont,
                                 const nlohmann::json& entry) {
  if (!std::isfinite(ve(dem).first)) return 0;
  const std::size_t n = entry.value("n_points", std::size_t{0});
  return std::isfinite(ve(cont).first) ? 1000000 + n : n;
}

nlohmann::json compare_param(const nlohmann::json& dem, const nlohmann::json& cont) {
  const auto [d, de] = ve(dem);
  const auto [c, ce] = ve(cont);
  return compare_quantity(d, de, c, ce);
}

// The flat comparison of one set of fits (the whole sweep, or one group of a varied sweep).
nlohmann::json comparison_of(const nlohmann::json& fits, const std::string& continuum_side) {
  nlohmann::json out = nlohmann::json::object();
  auto side_list = [&](const char* kind, const std::string& side) -> nlohmann::json {
    if (!fits.contains(kind) || !fits[kind].contains(side)) return nlohmann::json::array();
    return fits[kind][side];
  };
  // Beverloo: per fill height, then the representative one.
  const auto bd = side_list("beverloo", "dem"), bc = side_list("beverloo", continuum_side);
  double best_h = kNaN;
  std::size_t most = 0;
  for (const auto& e : bd) {
    const double H = number(e, "fill_height");
    const auto c = find_entry(bc, "fill_height", H);
    const nlohmann::json ce = c.is_null() ? nlohmann::json::object() : c;
    const std::string label = "H=" + e["fill_height"].dump();
    out["C_prime_by_fill_height"][label] = compare_param(member(e, "C_prime"), member(ce, "C_prime"));
    out["k_by_fill_height"][label] = compare_param(member(e, "k"), member(ce, "k"));
    const std::size_t n = representative_score(member(e, "C_prime"), member(ce, "C_prime"), e);
    if (n > most || (n == most && n > 0 && std::fabs(H - 250) < std::fabs(best_h - 250))) {
      most = n;
      best_h = H;
    }
  }
  if (std::isfinite(best_h)) {
    const auto e = find_entry(bd, "fill_height", best_h), c = find_entry(bc, "fill_height", best_h);
    out["C_prime"] = compare_param(member(e, "C_prime"), member(c, "C_prime"));
    out["C_prime"]["fill_height"] = best_h;
    out["k"] = compare_param(member(e, "k"), member(c, "k"));
    out["k"]["fill_height"] = best_h;
  }
  // Janssen: per orifice, then the representative one.
  const auto jd = side_list("janssen", "dem"), jc = side_list("janssen", continuum_side);
  double best_d = kNaN;
  most = 0;
  for (const auto& e : jd) {
    const double D = number(e, "orifice");
    const auto c = find_entry(jc, "orifice", D);
    const nlohmann::json ce = c.is_null() ? nlohmann::json::object() : c;
    const std::string label = "D=" + e["orifice"].dump();
    for (const char* part : {"base", "transition"}) {
      out[std::string("K_") + part + "_by_orifice"][label] =
          compare_param(member(member(e, part), "K"), member(member(ce, part), "K"));
    }
    const std::size_t n = representative_score(member(member(e, "base"), "K"),
                                               member(member(ce, "base"), "K"), member(e, "base"));
    if (n > most || (n == most && n > 0 && std::fabs(D - 14) < std::fabs(best_d - 14))) {
      most = n;
      best_d = D;
    }
  }
  if (std::isfinite(best_d)) {
    const auto e = find_entry(jd, "orifice", best_d), c = find_entry(jc, "orifice", best_d);
    for (const char* part : {"base", "transition"}) {
      const std::string key = std::string("K_") + part;
      out[key] = compare_param(member(member(e, part), "K"), member(member(c, part), "K"));
      out[key]["orifice"] = best_d;
    }
  }
  return out;
}

// y_t0 (the Janssen entries' mean over the fill heights) at the orifice of the group's K_base.
nlohmann::json compared_y_t0(const nlohmann::json& fits, const nlohmann::json& cmp, const std::string& continuum_side) {
  const double D = number(member(cmp, "K_base"), "orifice");
  auto entry = [&](const std::string& side) {
    return find_entry(member(member(fits, "janssen"), side.c_str()), "orifice", D);
  };
  const auto d = entry("dem"), c = entry(continuum_side);
  nlohmann::json q = compare_quantity(number(d, "y_t0"), number(d, "y_t0_stderr"), number(c, "y_t0"),
                                      number(c, "y_t0_stderr"));
  if (std::isfinite(D)) q["orifice"] = D;  // none when no Janssen fit stands for the group
  return q;
}

}  // namespace

nlohmann::json sweep_comparison(const nlohmann::json& fits, const std::string& continuum_side) {
  nlohmann::json out;
  out["agreement_criterion"] =
      "|continuum - DEM| <= 2 sqrt(stderr_DEM^2 + stderr_continuum^2), the fits' standard errors";
  if (fits.contains("groups")) {
    out["groups"] = nlohmann::json::array();
    for (const auto& g : fits["groups"]) {
      nlohmann::json c = comparison_of(g, continuum_side);
      c["y_t0"] = compared_y_t0(g, c, continuum_side);
      c["varied"] = g.at("varied");
      out["groups"].push_back(std::move(c));
    }
  } else {
    out.update(comparison_of(fits, continuum_side));
  }
  out["provenance"] = provenance_json();
  explain_nulls(out, sweep_comparison_null_reasons());
  return out;
}

std::vector<NullReason> sweep_comparison_null_reasons() {
  const std::string fits = "the fit's reason in compare/fits.json";
  return comparison_null_reasons(fits, fits, false);
}

}  // namespace silo
