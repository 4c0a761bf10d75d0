// Sweep files (TOML): a base case and the orifice sizes and/or fill heights to run it at.
//
//   [sweep]
//   base = "../demo.toml"        # the base case, relative to the sweep file
//   orifice = [9, 10, 11]        # D [d]; optional (default: the base case's D)
//   fill_height = [50, 100]      # H [d]; optional (default: the base case's H)
//   set = ["dem.runs=5"]         # optional "section.key=value" overrides for every point
//   continuum = true             # optional: run the continuum side too (default true)
//   dem = true                   # optional: run the DEM side (default true; false: a continuum-only
//                                # sweep, e.g. a rheology model's C', k and K on their own)
//   calibrated = false           # optional: also the continuum with the mu(I) calibrated from the
//                                # sweep's pooled DEM fields (default false; `sweep --calibrated`)
//
// The points are the product of the two lists. Validation is as strict as for case files: an
// unknown key, a wrong type, an empty list, a repeated value or a point whose case is invalid is a
// CaseError naming the sweep file and the key (the CLI exits with code 2 and writes nothing).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "compare/case/case.hpp"

namespace silo {

struct SweepPoint {
  double orifice = 0, fill_height = 0;  // D, H [d]
  std::string dir;                      // "points/H<H>_D<D>", relative to the sweep directory
  Case c;                               // the point's case, validated (case_file rules)
};

struct SweepSpec {
  std::filesystem::path file;          // the sweep file as given
  std::filesystem::path base;          // the base case (resolved against the sweep file's folder)
  std::string name;                    // the sweep file's stem: default SWEEPDIR = out/<name>
  std::vector<double> orifice, fill_height;  // as listed (one value each if not listed: the base's)
  std::vector<std::string> set;        // overrides applied to every point
  bool continuum = true;
  bool dem = true;
  bool calibrated = false;
  std::vector<SweepPoint> points;      // fill height major, orifice minor, in the listed order
};

// "H<H>_D<D>" with the shortest exact decimal form of each (e.g. H250_D9.5).
std::string sweep_point_name(double fill_height, double orifice);

// Parses and validates; the base case is read from disk and every point's case is built from it
// (base, then `set`, then silo.orifice and silo.fill_height) and checked. `extra_overrides`
// (the command line's --set) are applied after `set`. Throws CaseError.
SweepSpec parse_sweep(const std::string& toml_text, const std::filesystem::path& file,
                      const std::vector<std::string>& extra_overrides = {});
SweepSpec load_sweep(const std::filesystem::path& file,
                     const std::vector<std::string>& extra_overrides = {});

}  // namespace silo
