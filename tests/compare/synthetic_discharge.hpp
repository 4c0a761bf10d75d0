// A sweep-like directory for the discharge calibration through the program: points/P<D>/ with
// case.toml and a dem/summary.json holding the continuum's own observables with 1 % standard errors
// (the continuum solved by `siloflow continuum` with known parameters), so that a calibration can
// fit them back.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/compare/run_program.hpp"

namespace silo::testing {

// DIR (emptied) with base.toml (W = 16, H = 10, h = 0.5, the model, EXTRA_TOML), one point per
// orifice solved with TRUTH_KEY = TRUTH, and sweep.json listing them.
inline std::filesystem::path make_synthetic_discharge(const std::filesystem::path& dir, const std::string& model,
                                                      const std::string& truth_key, double truth,
                                                      const std::vector<int>& orifices,
                                                      const std::string& extra_toml = "") {
  namespace fs = std::filesystem;
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream(dir / "base.toml") << "[silo]\nwidth = 16.0\norifice = 6.0\nfill_height = 10.0\n"
                                     << "[continuum]\ncell_size = 0.5\n[rheology]\nmodel = \"" << model << "\"\n"
                                     << extra_toml;
  }
  nlohmann::json sweep = {{"points", nlohmann::json::array()}};
  for (int D : orifices) {
    const std::string point_name = std::string("P").append(std::to_string(D));  // (g++ 12 -Wrestrict on "P" + s)
    const fs::path p = dir / "points" / point_name;
    const auto r = siloflow("continuum '" + (dir / "base.toml").string() + "' --set silo.orifice=" + std::to_string(D) +
                                " --set " + truth_key + "=" + std::to_string(truth) + " --out '" + p.string() + "'",
                            dir / ("make_" + point_name + ".log"));
    EXPECT_EQ(r.status, 0) << r.output;
    const auto s = nlohmann::json::parse(read(p / "continuum" / "summary.json"));
    nlohmann::json dem;
    for (const char* k : {"mass_flow_rate", "sigma_yy_base_mean", "sigma_yy_at_y_t_axis", "y_t_axis"}) {
      dem[k] = s[k];
      dem[std::string(k) + "_stderr"] = s[k].is_number() ? nlohmann::json(0.01 * std::abs(s[k].get<double>())) : nlohmann::json();
    }
    dem["phi_bulk"] = s["bulk_density"];
    fs::create_directories(p / "dem");
    std::ofstream(p / "dem" / "summary.json") << dem.dump();
    sweep["points"].push_back({{"dir", "points/" + point_name}});
  }
  std::ofstream(dir / "sweep.json") << sweep.dump();
  return dir;
}

}  // namespace silo::testing
