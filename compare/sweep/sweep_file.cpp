// Sweep file parsing: strict like compare/case/case_file.cpp, so a typo in a sweep is never ignored.
#include "compare/sweep/sweep_file.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "compare/case/case_file.hpp"
#include "compare/case/toml_input.hpp"

namespace silo {

namespace {

std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string node_kind(const toml::node& n) {
  return n.is_string() ? "a string" : n.is_boolean() ? "a boolean" : n.is_integer() ? "an integer"
       : n.is_floating_point() ? "a real" : n.is_table() ? "a table" : n.is_array() ? "an array"
       : "a date/time";
}

// A non-empty array of distinct finite numbers (integers accepted), each in the key's range.
std::vector<double> number_list(const toml::node& node, const std::string& origin,
                                const std::string& key, bool allow_zero) {
  const auto* arr = node.as_array();
  if (!arr) throw CaseError(origin, key, "expected an array of numbers, got " + node_kind(node));
  if (arr->empty()) throw CaseError(origin, key, "the list is empty; give at least one value or "
                                                 "leave the key out");
  std::vector<double> out;
  std::set<double> seen;
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::node& e = *arr->get(i);
    const std::string where = key + "[" + std::to_string(i) + "]";
    double v = 0;
    if (auto d = e.value_exact<double>()) v = *d;
    else if (auto n = e.value_exact<std::int64_t>()) v = static_cast<double>(*n);
    else throw CaseError(origin, where, "expected a number, got " + node_kind(e));
    if (!std::isfinite(v) || v < 0 || (!allow_zero && v == 0))
      throw CaseError(origin, where, "value " + shortest(v) + " is outside the allowed range " +
                                         (allow_zero ? "[0, inf)" : "(0, inf)"));
    if (!seen.insert(v).second) throw CaseError(origin, where, "value " + shortest(v) + " is repeated");
    out.push_back(v);
  }
  return out;
}

}  // namespace

std::string sweep_point_name(double fill_height, double orifice) {
  // Appended piecewise: "H" + std::string&& trips GCC 12's false -Wrestrict positive.
  std::string name("H");
  name += shortest(fill_height);
  name += "_D";
  name += shortest(orifice);
  return name;
}

SweepSpec parse_sweep(const std::string& toml_text, const std::filesystem::path& file,
                      const std::vector<std::string>& extra_overrides) {
  const std::string origin = file.string();
  const toml::table root = parse_toml_input(toml_text, origin);
  SweepSpec s;
  s.file = file;
  s.name = file.stem().string();
  for (const auto& [k, node] : root) {
    const std::string section(k.str());
    if (section != "sweep")
      throw CaseError(origin, section, node.is_table() ? "unknown section (a sweep file has only [sweep])"
                                                       : "top-level keys are not allowed; put it in [sweep]");
    if (!node.is_table()) throw CaseError(origin, section, "expected a table [sweep]");
  }
  const toml::table* sweep = root["sweep"].as_table();
  if (!sweep) throw CaseError(origin, "sweep", "missing section [sweep]");
  bool have_base = false;
  for (const auto& [k, node] : *sweep) {
    const std::string key(k.str());
    const std::string full = "sweep." + key;
    if (key == "base") {
      auto v = node.value_exact<std::string>();
      if (!v) throw CaseError(origin, full, "expected a string (the base case file), got " + node_kind(node));
      if (v->empty()) throw CaseError(origin, full, "the base case path is empty");
      const std::filesystem::path p(*v);
      s.base = p.is_absolute() ? p : (file.parent_path() / p).lexically_normal();
      have_base = true;
    } else if (key == "orifice") {
      s.orifice = number_list(node, origin, full, false);
    } else if (key == "fill_height") {
      s.fill_height = number_list(node, origin, full, false);
    } else if (key == "set") {
      const auto* arr = node.as_array();
      if (!arr) throw CaseError(origin, full, "expected an array of \"section.key=value\" strings, got " +
                                                  node_kind(node));
      for (std::size_t i = 0; i < arr->size(); ++i) {
        auto v = arr->get(i)->value_exact<std::string>();
        if (!v) throw CaseError(origin, full + "[" + std::to_string(i) + "]",
                                "expected a string \"section.key=value\", got " + node_kind(*arr->get(i)));
        s.set.push_back(*v);
      }
    } else if (key == "continuum") {
      auto v = node.value_exact<bool>();
      if (!v) throw CaseError(origin, full, "expected a boolean, got " + node_kind(node));
      s.continuum = *v;
    } else if (key == "dem") {
      auto v = node.value_exact<bool>();
      if (!v) throw CaseError(origin, full, "expected a boolean, got " + node_kind(node));
      s.dem = *v;
    } else if (key == "calibrated") {
      auto v = node.value_exact<bool>();
      if (!v) throw CaseError(origin, full, "expected a boolean, got " + node_kind(node));
      s.calibrated = *v;
    } else {
      throw CaseError(origin, full, "unknown key in section [sweep] (allowed: base, orifice, "
                                    "fill_height, set, continuum, dem, calibrated)");
    }
  }
  if (!have_base) throw CaseError(origin, "sweep.base", "missing: the base case file is required");
  if (!s.dem && !s.continuum)
    throw CaseError(origin, "sweep.dem", "dem = false with continuum = false leaves nothing to run");
  if (!s.dem && s.calibrated)
    throw CaseError(origin, "sweep.calibrated", "the calibration needs the DEM's fields: not with dem = false");
  if (s.orifice.empty() && s.fill_height.empty())
    throw CaseError(origin, "sweep.orifice", "a sweep needs an orifice and/or a fill_height list");

  // The base with the sweep's overrides: errors in `set` are the sweep file's.
  std::vector<std::string> overrides = s.set;
  overrides.insert(overrides.end(), extra_overrides.begin(), extra_overrides.end());
  Case base;
  try {
    base = load_case(s.base, overrides);
  } catch (const CaseError& e) {
    for (const auto& o : extra_overrides)
      if (e.file() == "--set " + o) throw;  // the command line's own --set: its error as it is
    const bool in_set = e.file().rfind("--set ", 0) == 0;
    throw CaseError(origin, in_set ? "sweep.set" : "sweep.base", e.what());
  }
  if (!s.fill_height.empty() && base.grains.count != 0)
    throw CaseError(origin, "sweep.fill_height",
                    "the base case fixes grains.count = " + std::to_string(base.grains.count) +
                        "; a fill-height sweep needs grains.count = 0 (the count follows H)");
  const bool swept_d = !s.orifice.empty(), swept_h = !s.fill_height.empty();
  if (!swept_d) s.orifice = {base.silo.orifice};
  if (!swept_h) s.fill_height = {base.silo.fill_height};
  for (double H : s.fill_height)
    for (double D : s.orifice) {
      SweepPoint p;
      p.orifice = D;
      p.fill_height = H;
      p.dir = "points/" + sweep_point_name(H, D);
      std::vector<std::string> o = overrides;
      o.push_back("silo.orifice=" + shortest(D));
      o.push_back("silo.fill_height=" + shortest(H));
      try {
        p.c = load_case(s.base, o);
      } catch (const CaseError& e) {
        throw CaseError(origin, swept_d ? "sweep.orifice" : "sweep.fill_height",
                        "point H = " + shortest(H) + ", D = " + shortest(D) + ": " + e.what());
      }
      p.c.name = s.name + "_" + sweep_point_name(H, D);
      s.points.push_back(std::move(p));
    }
  return s;
}

SweepSpec load_sweep(const std::filesystem::path& file, const std::vector<std::string>& extra_overrides) {
  return parse_sweep(read_input_file(file, "sweep file"), file, extra_overrides);
}

}  // namespace silo
