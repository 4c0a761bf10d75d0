// Sweep files (TOML): a base case and the orifice sizes and/or fill heights to run it at.
//
//   [sweep]
//   base = "../demo.toml"        # the base case, relative to the sweep file
//   orifice = [9, 10, 11]        # D [d]; optional (default: the base case's D)
//   fill_height = [50, 100]      # H [d]; optional (default: the base case's H)
//   cross = {orifice = 14, fill_height = 250}  # optional: not the product of the two lists but
//                                # two arms, the fill heights at D = 14 and the orifices at H = 250
//   set = ["dem.runs=5"]         # optional "section.key=value" overrides for every point
//   continuum = true             # optional: run the continuum side too (default true)
//   dem = true                   # optional: run the DEM side (default true; false: a continuum-only
//                                # sweep, e.g. a rheology model's C', k and K on their own)
//   calibrated = false           # optional: also the continuum with the mu(I) calibrated from the
//                                # sweep's pooled DEM fields (default false; `sweep --calibrated`)
//
//   [sweep.vary]                 # optional: any other case key and its values
//   "contact.tangential_damping_ratio" = [0.3, 1, 3]
//   "contact.wall_tangential_damping_ratio" = [0.3, 1, 3]
//   combine = "product"          # or "zip": the i-th value of every key together (equal lengths)
//
// The points are the product of the orifice and fill-height lists (or their two arms), for each combination of the
// varied values (combinations outermost, in the file's key order). Validation is as strict as for case files: an
// unknown key, a wrong type, an empty list, a repeated value or a point whose case is invalid is a
// CaseError naming the sweep file and the key (the CLI exits with code 2 and writes nothing).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/case/case.hpp"

namespace silo {

// Where the two arms of a sweep.cross sweep meet.
struct SweepCross {
  double orifice = 0, fill_height = 0;  // D, H [d]
};

// One key of [sweep.vary]: its values as the schema types them (a real as a double).
struct SweepAxis {
  std::string key;                     // "section.key"
  std::vector<nlohmann::json> values;  // in the listed order, distinct
  std::string label;                   // in point names: the key's leaf ("tangential_damping_ratio"),
                                       // or "section_key" where two varied keys share a leaf
};

struct SweepPoint {
  double orifice = 0, fill_height = 0;  // D, H [d]
  // The point's value of each varied key ({"contact.friction": 0.5, ...}); empty when nothing
  // is varied. Points with equal `varied` form one group of the fits.
  nlohmann::json varied = nlohmann::json::object();
  std::string dir;  // "points/H<H>_D<D>[_<label>_<value>...]", relative to the sweep directory
  Case c;           // the point's case, validated (case_file rules)
};

struct SweepSpec {
  std::filesystem::path file;          // the sweep file as given
  std::filesystem::path base;          // the base case (resolved against the sweep file's folder)
  std::string name;                    // the sweep file's stem: default SWEEPDIR = out/<name>
  std::vector<double> orifice, fill_height;  // as listed (one value each if not listed: the base's)
  std::optional<SweepCross> cross;     // the arms instead of the product of the lists
  std::vector<std::string> set;        // overrides applied to every point
  bool continuum = true;
  bool dem = true;
  bool calibrated = false;
  std::vector<SweepAxis> vary;         // [sweep.vary] in the file's order; empty: nothing varied
  std::string combine = "product";     // "product" or "zip" (of the varied keys' lists)
  // Each combination of the varied values, then fill height, then orifice, in the listed orders
  // (with `cross`: the fill-height arm, then the rest of the orifice arm).
  std::vector<SweepPoint> points;
};

// "H<H>_D<D>" with the shortest exact decimal form of each (e.g. H250_D9.5).
std::string sweep_point_name(double fill_height, double orifice);

// A varied value as point names and tables write it: a number's shortest exact decimal ("0.3",
// "10"), a boolean's true/false, a string as it is.
std::string sweep_value_text(const nlohmann::json& value);

// Parses and validates; the base case is read from disk and every point's case is built from it
// (base, then `set`, then the varied values, then silo.orifice and silo.fill_height) and checked.
// Every varied value is checked against its key's schema first; a varied key that is
// silo.orifice or silo.fill_height, or that `set` or `extra_overrides` also set, is refused. `extra_overrides`
// (the command line's --set) are applied after `set`. Throws CaseError.
SweepSpec parse_sweep(const std::string& toml_text, const std::filesystem::path& file,
                      const std::vector<std::string>& extra_overrides = {});
SweepSpec load_sweep(const std::filesystem::path& file,
                     const std::vector<std::string>& extra_overrides = {});

}  // namespace silo
