// Sweep file parsing: strict like compare/case/case_file.cpp, so a typo in a sweep is never ignored.
#include "compare/sweep/sweep_file.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <toml++/toml.h>

#include "compare/case/case_file.hpp"
#include "compare/case/toml_input.hpp"
#include "compare/io/number_text.hpp"

namespace silo {

namespace {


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
      throw CaseError(origin, where, "value " + shortest_decimal(v) + " is outside the allowed range " +
                                         (allow_zero ? "[0, inf)" : "(0, inf)"));
    if (!seen.insert(v).second) throw CaseError(origin, where, "value " + shortest_decimal(v) + " is repeated");
    out.push_back(v);
  }
  return out;
}

// The TOML text of a value node (toml++'s own printing; strings quoted), for the schema check.
std::string toml_text(const toml::node& n) {
  std::ostringstream s;
  n.visit([&](const auto& v) { s << v; });
  return s.str();
}

// A checked value as a --set override's TOML value: reals always with a point or exponent so
// that they stay reals, strings quoted.
std::string override_text(const nlohmann::json& v) {
  if (v.is_number_float()) return toml_float(v.get<double>());
  if (v.is_string()) return toml_text(toml::value<std::string>(v.get<std::string>()));
  return v.dump();  // integers and booleans read the same in TOML
}

// The case keys of [sweep.vary] with their value lists, in the file's order: a quoted key
// ("contact.friction" = [...]) is one entry, a dotted one (contact.friction = [...]) a nested
// table, so both spellings are walked. `combine` is the table's one option.
void collect_vary(const toml::table& t, const std::string& prefix, const std::string& origin,
                  std::vector<std::pair<std::string, const toml::node*>>& keys, std::string& combine) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix + std::string(k.str());
    if (prefix.empty() && key == "combine") {
      auto v = node.value_exact<std::string>();
      if (!v || (*v != "product" && *v != "zip"))
        throw CaseError(origin, "sweep.vary.combine", "expected \"product\" or \"zip\", got " +
                                                          (v ? "\"" + *v + "\"" : node_kind(node)));
      combine = *v;
    } else if (const auto* sub = node.as_table()) {
      collect_vary(*sub, key + ".", origin, keys, combine);
    } else {
      keys.emplace_back(key, &node);
    }
  }
  std::stable_sort(keys.begin(), keys.end(), [](const auto& a, const auto& b) {
    const auto &pa = a.second->source().begin, &pb = b.second->source().begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  });
}

// The key a "section.key=value" override sets ("" if it has no '=').
std::string override_key(const std::string& o) {
  const auto eq = o.find('=');
  if (eq == std::string::npos) return "";
  const auto b = o.find_first_not_of(" \t"), e = o.find_last_not_of(" \t", eq - 1);
  return b == std::string::npos || e == std::string::npos || e < b ? "" : o.substr(b, e - b + 1);
}

std::vector<SweepAxis> parse_vary(const toml::node& node, const std::string& origin, const SweepSpec& s,
                                  const std::vector<std::string>& extra_overrides, std::string& combine) {
  const auto* table = node.as_table();
  if (!table) throw CaseError(origin, "sweep.vary", "expected a table [sweep.vary], got " + node_kind(node));
  std::vector<std::pair<std::string, const toml::node*>> keys;
  collect_vary(*table, "", origin, keys, combine);
  if (keys.empty()) throw CaseError(origin, "sweep.vary", "names no case key; give at least one or leave it out");
  std::vector<SweepAxis> axes;
  for (const auto& [key, value_node] : keys) {
    const std::string where = "sweep.vary." + key;
    if (key == "silo.orifice" || key == "silo.fill_height")
      throw CaseError(origin, where, "the orifice and the fill height are swept by sweep." +
                                         key.substr(5) + ", not by [sweep.vary]");
    for (const auto& o : s.set)
      if (override_key(o) == key)
        throw CaseError(origin, where, "also set by sweep.set (\"" + o + "\"): a key is either varied or set");
    for (const auto& o : extra_overrides)
      if (override_key(o) == key)
        throw CaseError(origin, where, "also set by --set " + o + ": a key is either varied or set");
    const auto* arr = value_node->as_array();
    if (!arr) throw CaseError(origin, where, "expected an array of values, got " + node_kind(*value_node));
    if (arr->empty()) throw CaseError(origin, where, "the list is empty; give at least one value or leave the key out");
    SweepAxis axis;
    axis.key = key;
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const std::string at = where + "[" + std::to_string(i) + "]";
      nlohmann::json v = checked_case_value(key, toml_text(*arr->get(i)), origin, at);
      if (std::find(axis.values.begin(), axis.values.end(), v) != axis.values.end())
        throw CaseError(origin, at, key + " = " + sweep_value_text(v) + " is repeated");
      axis.values.push_back(std::move(v));
    }
    axes.push_back(std::move(axis));
  }
  // Point names use the key's leaf, readable where it is unambiguous.
  std::map<std::string, int> leaves;
  for (const auto& a : axes) ++leaves[a.key.substr(a.key.rfind('.') + 1)];
  for (auto& a : axes) {
    const std::string leaf = a.key.substr(a.key.rfind('.') + 1);
    a.label = leaves[leaf] == 1 ? leaf : a.key.substr(0, a.key.rfind('.')) + "_" + leaf;
  }
  if (combine == "zip")
    for (const auto& a : axes)
      if (a.values.size() != axes.front().values.size())
        throw CaseError(origin, "sweep.vary.combine",
                        "zip needs lists of equal length: " + axes.front().key + " has " +
                            std::to_string(axes.front().values.size()) + " values, " + a.key + " has " +
                            std::to_string(a.values.size()));
  return axes;
}

// sweep.cross = {orifice = D, fill_height = H}: both positive numbers.
SweepCross parse_cross(const toml::node& node, const std::string& origin, const std::string& full) {
  const auto* t = node.as_table();
  if (!t) throw CaseError(origin, full, "expected a table {orifice = D, fill_height = H}, got " + node_kind(node));
  double d = std::nan(""), h = std::nan("");
  for (const auto& [k, v] : *t) {
    const std::string name(k.str());
    if (name != "orifice" && name != "fill_height")
      throw CaseError(origin, full + "." + name, "unknown key (allowed: orifice, fill_height)");
    const auto x = v.is_number() ? v.value<double>() : std::nullopt;
    if (!x) throw CaseError(origin, full + "." + name, "expected a number, got " + node_kind(v));
    if (!std::isfinite(*x) || *x <= 0)
      throw CaseError(origin, full + "." + name, "value " + shortest_decimal(*x) + " is outside the allowed range (0, inf)");
    (name == "orifice" ? d : h) = *x;
  }
  if (std::isnan(d) || std::isnan(h))
    throw CaseError(origin, full, "needs both orifice and fill_height (where the two arms cross)");
  return {d, h};
}

// The (H, D) of one combination's points: the product of the two lists (fill height major), or,
// with sweep.cross, the fill heights at its orifice and then the orifices at its fill height, the
// shared point once: the paper's Janssen and Beverloo arms without the points neither fit uses.
std::vector<std::pair<double, double>> geometry(const SweepSpec& s) {
  std::vector<std::pair<double, double>> out;
  if (!s.cross) {
    for (double H : s.fill_height)
      for (double D : s.orifice) out.emplace_back(H, D);
    return out;
  }
  for (double H : s.fill_height) out.emplace_back(H, s.cross->orifice);
  for (double D : s.orifice)
    if (std::find(out.begin(), out.end(), std::pair{s.cross->fill_height, D}) == out.end())
      out.emplace_back(s.cross->fill_height, D);
  return out;
}

// The combinations of the varied values: the product (the last key fastest) or the zip.
std::vector<std::vector<nlohmann::json>> combinations(const std::vector<SweepAxis>& axes, const std::string& combine) {
  std::vector<std::vector<nlohmann::json>> out{{}};
  if (combine == "zip") {
    out.assign(axes.empty() ? 1 : axes.front().values.size(), {});
    for (std::size_t i = 0; i < out.size(); ++i)
      for (const auto& a : axes) out[i].push_back(a.values[i]);
    return out;
  }
  for (const auto& a : axes) {
    std::vector<std::vector<nlohmann::json>> next;
    for (const auto& partial : out)
      for (const auto& v : a.values) {
        next.push_back(partial);
        next.back().push_back(v);
      }
    out = std::move(next);
  }
  return out;
}

}  // namespace

std::string sweep_value_text(const nlohmann::json& value) {
  if (value.is_number()) return shortest_decimal(value.get<double>());
  if (value.is_string()) return value.get<std::string>();
  return value.dump();
}

std::string sweep_point_name(double fill_height, double orifice) {
  // Appended piecewise: "H" + std::string&& trips GCC 12's false -Wrestrict positive.
  std::string name("H");
  name += shortest_decimal(fill_height);
  name += "_D";
  name += shortest_decimal(orifice);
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
  const toml::node* vary_node = nullptr;  // parsed after `set`, which it is checked against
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
    } else if (key == "vary") {
      vary_node = &node;
    } else if (key == "cross") {
      s.cross = parse_cross(node, origin, full);
    } else if (key == "calibrated") {
      auto v = node.value_exact<bool>();
      if (!v) throw CaseError(origin, full, "expected a boolean, got " + node_kind(node));
      s.calibrated = *v;
    } else {
      throw CaseError(origin, full, "unknown key in section [sweep] (allowed: base, orifice, "
                                    "fill_height, cross, set, continuum, dem, calibrated, [sweep.vary])");
    }
  }
  if (!have_base) throw CaseError(origin, "sweep.base", "missing: the base case file is required");
  if (!s.dem && !s.continuum)
    throw CaseError(origin, "sweep.dem", "dem = false with continuum = false leaves nothing to run");
  if (!s.dem && s.calibrated)
    throw CaseError(origin, "sweep.calibrated", "the calibration needs the DEM's fields: not with dem = false");
  if (s.cross && (s.orifice.empty() || s.fill_height.empty()))
    throw CaseError(origin, "sweep.cross", "the two arms need an orifice and a fill_height list");
  if (vary_node) s.vary = parse_vary(*vary_node, origin, s, extra_overrides, s.combine);
  if (s.orifice.empty() && s.fill_height.empty() && s.vary.empty())
    throw CaseError(origin, "sweep.orifice", "a sweep needs an orifice or fill_height list or [sweep.vary]");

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
  std::set<std::string> dirs;
  for (const auto& combo : combinations(s.vary, s.combine))
    for (const auto& [H, D] : geometry(s)) {
      SweepPoint p;
      p.orifice = D;
      p.fill_height = H;
      std::string name = sweep_point_name(H, D);
      std::string where = "point H = " + shortest_decimal(H) + ", D = " + shortest_decimal(D);
      std::vector<std::string> o = overrides;
      for (std::size_t a = 0; a < s.vary.size(); ++a) {
        p.varied[s.vary[a].key] = combo[a];
        name += "_" + s.vary[a].label + "_" + sweep_value_text(combo[a]);
        where += ", " + s.vary[a].key + " = " + sweep_value_text(combo[a]);
        o.push_back(s.vary[a].key + "=" + override_text(combo[a]));
      }
      o.push_back("silo.orifice=" + shortest_decimal(D));
      o.push_back("silo.fill_height=" + shortest_decimal(H));
      try {
        p.c = load_case(s.base, o);
      } catch (const CaseError& e) {
        const bool by_vary = p.varied.contains(e.key());
        throw CaseError(origin, by_vary ? "sweep.vary." + e.key() : swept_d ? "sweep.orifice"
                                : swept_h ? "sweep.fill_height" : "sweep.vary",
                        where + ": " + e.what());
      }
      if (swept_h && p.c.grains.count != 0)  // a varied grains.count
        throw CaseError(origin, "sweep.vary.grains.count",
                        where + ": a fill-height sweep needs grains.count = 0 (the count follows H)");
      p.dir = "points/" + name;
      if (!dirs.insert(p.dir).second)
        throw CaseError(origin, "sweep.vary", where + ": its directory " + p.dir + " is another point's too");
      p.c.name = s.name + "_" + name;
      s.points.push_back(std::move(p));
    }
  return s;
}

SweepSpec load_sweep(const std::filesystem::path& file, const std::vector<std::string>& extra_overrides) {
  return parse_sweep(read_input_file(file, "sweep file"), file, extra_overrides);
}

}  // namespace silo
