// `siloflow sweep` end to end on a tiny sweep (W = 16, H = 10, D = 5, 6, 7, windows of a few time
// units, the continuum on a coarse grid for a few time units): it writes sweep.json, fits.json and
// compare/summary.json in the format of docs/outputs.md section 6; a second invocation runs
// nothing and writes the same fits.json; a sweep file whose points differ from what is on disk is
// refused with exit code 2. `--calibrated` on the same points, with their DEM fields replaced by
// fields of a known mu(I) law (tests/compare/synthetic_mu_of_I.hpp), recovers the law, solves
// every point's continuum with it and adds the third side to fits.json and the "calibrated"
// comparison; fields from which no calibration can be made stop the sweep with a clear error.
// `reanalyse` of the sweep reproduces the analysis the runs wrote (same rules, same fields) and
// records what it did; a directory of neither kind is refused with exit code 2.
#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <hdf5.h>
#include <nlohmann/json.hpp>

#include "compare/fields/field_io.hpp"
#include "compare/io/null_warnings.hpp"
#include "run_program.hpp"
#include "synthetic_mu_of_I.hpp"

namespace {

namespace fs = std::filesystem;

using silo::testing::Invocation;
using silo::testing::read;
using silo::testing::siloflow;

// An empty temporary folder NAME holding base.toml, the tiny sweeps' base case. Its name carries a
// hash of the build folder: worktrees sharing /tmp would otherwise run their tests in one folder and
// overwrite each other's sweeps (seen: a calibration rewritten between a run and its check).
fs::path fresh_dir_with_tiny_base(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       (name + "_" + std::to_string(std::hash<std::string>{}(SILOFLOW_BINARY_DIR) % 1000000));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "base.toml") << "[silo]\nwidth = 16.0\norifice = 6.0\nfill_height = 10.0\n"
                                      "[dem]\nsettle_time = 5.0\ntransient_time = 2.0\n"
                                      "average_time = 4.0\nsample_interval = 0.25\nblock_time = 1.0\n"
                                      "[continuum]\ncell_size = 0.5\nt_max = 4.0\n";
  return dir;
}

class SweepRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fresh_dir_with_tiny_base("siloflow_sweep_run_test");
    std::ofstream(dir_ / "tiny.toml") << "[sweep]\nbase = \"base.toml\"\norifice = [5, 6, 7]\n"
                                         "fill_height = [10]\n";
    first_ = siloflow("sweep '" + (dir_ / "tiny.toml").string() + "' --out '" + (dir_ / "out").string() +
                          "' -j 2",
                      dir_ / "first.log");
    fits_first_ = read(dir_ / "out" / "compare" / "fits.json");
  }
  static fs::path dir_;
  static Invocation first_;
  static std::string fits_first_;
};
fs::path SweepRun::dir_;
Invocation SweepRun::first_;
std::string SweepRun::fits_first_;

TEST_F(SweepRun, WritesPointsSweepJsonFitsAndReport) {
  ASSERT_EQ(first_.status, 0) << first_.output;
  const fs::path out = dir_ / "out";
  const auto sweep = nlohmann::json::parse(read(out / "sweep.json"));
  ASSERT_EQ(sweep["points"].size(), 3u);
  for (const auto& p : sweep["points"]) {
    const fs::path pd = out / p["dir"].get<std::string>();
    EXPECT_TRUE(p["done"].get<bool>());
    EXPECT_DOUBLE_EQ(p["fill_height"].get<double>(), 10);
    for (const char* f : {"case.toml", "dem/summary.json", "dem/fields.h5", "continuum/summary.json",
                          "compare/summary.json"})
      EXPECT_TRUE(fs::exists(pd / f)) << pd / f;
  }
  EXPECT_EQ(sweep["points"][0]["dir"], "points/H10_D5");
  // Both sides write their outlet profile on the shared grid (compare/fields/outlet_profile.hpp),
  // and the comparison splits the flux ratio into its density and velocity factors.
  for (const auto& p : sweep["points"]) {
    const fs::path pd = out / p["dir"].get<std::string>();
    for (const char* side : {"dem", "continuum"}) {
      std::vector<silo::NamedTable> tables;
      (void)silo::read_fields_h5(pd / side / "fields.h5", nullptr, &tables);
      const silo::NamedTable* outlet = nullptr;
      for (const auto& t : tables)
        if (t.name == "outlet") outlet = &t;
      ASSERT_NE(outlet, nullptr) << pd / side;
      EXPECT_EQ(outlet->column_names[0], "x");
      EXPECT_FALSE(outlet->columns[0].empty()) << pd / side;
      const auto s = nlohmann::json::parse(read(pd / side / "summary.json"));
      EXPECT_TRUE(s["outlet"]["flux"].is_number()) << pd / side;
    }
    const auto cmp = nlohmann::json::parse(read(pd / "compare" / "summary.json"));
    const auto& dec = cmp["outlet"]["decomposition"];
    ASSERT_TRUE(dec["flux_ratio"]["value"].is_number()) << cmp["outlet"].dump();
    EXPECT_NEAR(dec["density_factor"]["value"].get<double>() * dec["velocity_factor"]["value"].get<double>(),
                dec["flux_ratio"]["value"].get<double>(), 1e-12);
  }
  const auto fits = nlohmann::json::parse(fits_first_);
  for (const char* side : {"dem", "continuum"}) {
    const auto& b = fits["beverloo"][side];
    ASSERT_EQ(b.size(), 1u) << side;
    EXPECT_DOUBLE_EQ(b[0]["fill_height"].get<double>(), 10);
    EXPECT_EQ(b[0]["n_points"], 3);
    EXPECT_TRUE(b[0]["C_prime"]["value"].is_number()) << b[0].dump();
    EXPECT_TRUE(b[0]["C_prime"]["stderr"].is_number()) << b[0].dump();
    EXPECT_TRUE(b[0]["k"]["value"].is_number());
    EXPECT_TRUE(b[0]["phi0"].is_number());
    // One fill height: every Janssen fit is recorded with its reason, not fatal.
    ASSERT_EQ(fits["janssen"][side].size(), 3u);
    for (const auto& j : fits["janssen"][side]) {
      EXPECT_TRUE(j["base"]["K"]["value"].is_null());
      EXPECT_TRUE(j["base"]["reason"].is_string());
      EXPECT_DOUBLE_EQ(j["W"].get<double>(), 16);
      EXPECT_DOUBLE_EQ(j["mu_w"].get<double>(), 0.4);
    }
    EXPECT_DOUBLE_EQ(fits["velocity_scaling"][side]["fill_height"].get<double>(), 10);
    EXPECT_TRUE(fits["velocity_scaling"][side].contains("v_o"));
  }
  const auto cmp = nlohmann::json::parse(read(out / "compare" / "summary.json"));
  for (const char* k : {"dem", "continuum", "ratio", "agree"}) EXPECT_TRUE(cmp["C_prime"].contains(k));
  EXPECT_TRUE(cmp["k"]["dem"]["value"].is_number());
  EXPECT_TRUE(fs::exists(out / "report.html"));
}

TEST_F(SweepRun, SecondInvocationRunsNothingAndGivesTheSameFits) {
  ASSERT_EQ(first_.status, 0) << first_.output;
  const fs::path summary = dir_ / "out" / "points" / "H10_D6" / "dem" / "summary.json";
  const auto before = fs::last_write_time(summary);
  const Invocation again = siloflow("sweep '" + (dir_ / "tiny.toml").string() + "' --out '" +
                                 (dir_ / "out").string() + "' --no-report",
                             dir_ / "second.log");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(again.output.find("started"), std::string::npos) << again.output;
  EXPECT_EQ(fs::last_write_time(summary), before);
  // The same fits; only the record of when they were written differs.
  auto fits = nlohmann::json::parse(read(dir_ / "out" / "compare" / "fits.json"));
  auto first = nlohmann::json::parse(fits_first_);
  for (auto* j : {&fits, &first}) j->at("provenance").erase("created_utc");
  EXPECT_EQ(fits, first);
}

TEST_F(SweepRun, ChangedPointsAreRefused) {
  ASSERT_EQ(first_.status, 0) << first_.output;
  std::ofstream(dir_ / "changed.toml") << "[sweep]\nbase = \"base.toml\"\norifice = [5, 6]\n"
                                          "fill_height = [10]\nset = [\"dem.seed=2\"]\n";
  const Invocation r = siloflow("sweep '" + (dir_ / "changed.toml").string() + "' --out '" +
                             (dir_ / "out").string() + "' --no-report",
                         dir_ / "changed.log");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("different case"), std::string::npos) << r.output;
}

// A copy of a sweep whose points' DEM fields are replaced by `fields(k)` (default: the first
// sweep's points).
fs::path copy_with_fields(const fs::path& from, const fs::path& to,
                          const std::function<silo::FieldSet(unsigned)>& fields,
                          const std::vector<std::string>& points = {"H10_D5", "H10_D6", "H10_D7"}) {
  fs::remove_all(to);
  fs::copy(from, to, fs::copy_options::recursive);
  unsigned k = 0;
  for (const std::string& point : points)
    silo::write_fields_h5(to / "points" / point / "dem" / "fields.h5", fields(++k), {{"source", "synthetic"}});
  return to;
}

TEST_F(SweepRun, CalibratedContinuumRecoversAKnownLawAndAddsAThirdSide) {
  ASSERT_EQ(first_.status, 0) << first_.output;
  const fs::path out = copy_with_fields(dir_ / "out", dir_ / "calibrated",
                                        [](unsigned k) { return silo::synthetic::synthetic_fields(k); });
  const auto args = "sweep '" + (dir_ / "tiny.toml").string() + "' --out '" + out.string() +
                    "' --calibrated --no-report";
  const Invocation r = siloflow(args, dir_ / "calibrated.log");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto cal = nlohmann::json::parse(read(out / "calibration" / "calibration.json"));
  for (const auto& [key, truth] : {std::pair{"mu_s", silo::synthetic::kMuS}, std::pair{"mu_2", silo::synthetic::kMu2},
                                   std::pair{"I0", silo::synthetic::kI0}})
    EXPECT_NEAR(cal[key]["value"].get<double>(), truth, 3 * cal[key]["stderr"].get<double>()) << key;
  for (const char* point : {"H10_D5", "H10_D6", "H10_D7"}) {
    const auto sum = nlohmann::json::parse(read(out / "points" / point / "continuum_calibrated" / "summary.json"));
    EXPECT_EQ(sum["rheology"]["mu_s"].get<double>(), cal["mu_s"]["value"].get<double>()) << point;
    EXPECT_EQ(sum["rheology"]["I0"].get<double>(), cal["I0"]["value"].get<double>()) << point;
    EXPECT_TRUE(sum["mass_flow_rate"].is_number()) << point;
    EXPECT_TRUE(fs::exists(out / "points" / point / "continuum_calibrated" / "fields.h5")) << point;
  }
  const auto fits = nlohmann::json::parse(read(out / "compare" / "fits.json"));
  ASSERT_TRUE(fits["beverloo"].contains("continuum_calibrated"));
  EXPECT_TRUE(fits["beverloo"]["continuum_calibrated"][0]["C_prime"]["value"].is_number());
  const auto cmp = nlohmann::json::parse(read(out / "compare" / "summary.json"));
  ASSERT_TRUE(cmp.contains("calibrated"));
  EXPECT_TRUE(cmp["calibrated"]["C_prime"]["continuum"]["value"].is_number());
  EXPECT_EQ(cmp["calibrated"]["rheology"]["mu_s"].get<double>(), cal["mu_s"]["value"].get<double>());
  // The literature comparison is unchanged by the third side.
  EXPECT_EQ(cmp["C_prime"]["continuum"], nlohmann::json::parse(fits_first_)["beverloo"]["continuum"][0]["C_prime"]);
  // Restart: the calibration is the same, so no calibrated point is solved again.
  const Invocation again = siloflow(args, dir_ / "calibrated_again.log");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(again.output.find("started"), std::string::npos) << again.output;
}

TEST_F(SweepRun, CalibrationThatCannotBeMadeStopsTheSweepNamingIt) {
  ASSERT_EQ(first_.status, 0) << first_.output;
  const fs::path out = copy_with_fields(dir_ / "out", dir_ / "uncalibratable", [](unsigned k) {
    silo::FieldSet f = silo::synthetic::synthetic_fields(k);
    for (double& v : f.fields["phi"].value) v = 0.1;  // all dilute: no cell passes the selection
    return f;
  });
  const Invocation r = siloflow("sweep '" + (dir_ / "tiny.toml").string() + "' --out '" + out.string() +
                                    "' --calibrated --no-report",
                                dir_ / "uncalibratable.log");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("calibration failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("cells pass"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "points" / "H10_D5" / "continuum_calibrated"));
}

// `siloflow calibrate SWEEPDIR` pools the points like `sweep --calibrated`, and its selection can
// be narrowed from the command line; an inconsistent selection is an input error.
TEST_F(SweepRun, CalibrateCommandPoolsASweepWithAChosenSelection) {
  ASSERT_EQ(first_.status, 0) << first_.output;
  const fs::path out = copy_with_fields(dir_ / "out", dir_ / "calibrate_cmd",
                                        [](unsigned k) { return silo::synthetic::synthetic_fields(k); });
  const Invocation all = siloflow("calibrate '" + out.string() + "'", dir_ / "calibrate_all.log");
  ASSERT_EQ(all.status, 0) << all.output;
  const auto wide = nlohmann::json::parse(read(out / "calibration" / "calibration.json"));
  EXPECT_EQ(wide["sources"].size(), 3u);
  const Invocation narrow = siloflow("calibrate '" + out.string() + "' --min-I 0.01", dir_ / "calibrate_narrow.log");
  ASSERT_EQ(narrow.status, 0) << narrow.output;
  const auto j = nlohmann::json::parse(read(out / "calibration" / "calibration.json"));
  EXPECT_DOUBLE_EQ(j["selection"]["min_I"].get<double>(), 0.01);
  EXPECT_LT(j["cells_used"].get<int>(), wide["cells_used"].get<int>());
  EXPECT_GE(j["I_range"][0].get<double>(), 0.01);
  const Invocation bad = siloflow("calibrate '" + out.string() + "' --min-I 0.5 --max-I 0.1", dir_ / "calibrate_bad.log");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("--min-I"), std::string::npos) << bad.output;
  const Invocation none = siloflow("calibrate '" + (dir_ / "nothing_here").string() + "'", dir_ / "calibrate_none.log");
  EXPECT_EQ(none.status, 2) << none.output;
  // The same selection check for `sweep --calibrated`, before anything is solved or written.
  const Invocation sweep_bad = siloflow("sweep '" + (dir_ / "tiny.toml").string() + "' --out '" + out.string() +
                                            "' --calibrated --calibration-min-I 0.5 --calibration-max-I 0.1",
                                        dir_ / "calibrate_sweep_bad.log");
  EXPECT_EQ(sweep_bad.status, 2) << sweep_bad.output;
  EXPECT_NE(sweep_bad.output.find("--calibration-min-I"), std::string::npos) << sweep_bad.output;
  EXPECT_FALSE(fs::exists(out / "points" / "H10_D5" / "continuum_calibrated"));
}

TEST_F(SweepRun, ReanalyseReproducesTheRunsOwnAnalysis) {
  ASSERT_EQ(first_.status, 0) << first_.output;
  const fs::path out = dir_ / "reanalysed";
  fs::remove_all(out);
  fs::copy(dir_ / "out", out, fs::copy_options::recursive);
  const Invocation r = siloflow("reanalyse '" + out.string() + "'", dir_ / "reanalyse.log");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* point : {"H10_D5", "H10_D6", "H10_D7"}) {
    for (const char* side : {"dem", "continuum"}) {
      const auto before = nlohmann::json::parse(read(dir_ / "out" / "points" / point / side / "summary.json"));
      const auto after = nlohmann::json::parse(read(out / "points" / point / side / "summary.json"));
      for (const char* key : {"y_t_axis", "sigma_yy_at_y_t_axis"})
        EXPECT_EQ(after[key], before[key]) << point << " " << side << " " << key;
      EXPECT_EQ(after["analysis"]["reanalysed_by"], "siloflow reanalyse") << point << " " << side;
      EXPECT_EQ(after["analysis"]["before"]["y_t_axis"], before["y_t_axis"]);
      EXPECT_EQ(after["mass_flow_rate"], before["mass_flow_rate"]);  // untouched
      // Its nulls, the old values it records among them, are explained anew.
      EXPECT_EQ(after["warnings"].dump().find(silo::kUnexplainedNull), std::string::npos) << after["warnings"].dump();
    }
    EXPECT_TRUE(fs::exists(out / "points" / point / "compare" / "summary.json"));
    // The continuum writes y_t(x) as the DEM does, so no reader re-derives it.
    std::vector<silo::NamedTable> tables;
    (void)silo::read_fields_h5(dir_ / "out" / "points" / point / "continuum" / "fields.h5", nullptr, &tables);
    bool has_transition = false;
    for (const auto& t : tables) has_transition = has_transition || (t.name == "transition" && !t.columns[1].empty());
    EXPECT_TRUE(has_transition) << point;
  }
  EXPECT_NE(r.output.find("rerun `siloflow sweep SWEEP`"), std::string::npos) << r.output;
  const Invocation bad = siloflow("reanalyse '" + (dir_ / "nothing_here").string() + "'", dir_ / "reanalyse_bad.log");
  EXPECT_EQ(bad.status, 2) << bad.output;
}

// Every null of a JSON document, by path as the warnings write it (array indices as [*]).
void null_paths(const nlohmann::json& j, const std::string& path, std::set<std::string>& out) {
  if (j.is_null()) {
    out.insert(path);
  } else if (j.is_object()) {
    for (const auto& [k, v] : j.items())
      if (!(path.empty() && k == "warnings")) null_paths(v, path.empty() ? k : path + "." + k, out);
  } else if (j.is_array()) {
    for (const auto& v : j) null_paths(v, path + "[*]", out);
  }
}

// The tiny sweep is shallow (H = 10: no y_t0) and narrow (W = 16, D = 5-7: no base 3 d clear of
// the corners and the walls), so its summaries have nulls of every kind; each must be named by a
// warning with a reason, and every file must say which code wrote it.
TEST_F(SweepRun, EveryOutputHasProvenanceAndEveryNullAWarning) {
  ASSERT_EQ(first_.status, 0) << first_.output;
  const fs::path out = dir_ / "out";
  std::vector<fs::path> files{out / "compare" / "fits.json", out / "compare" / "summary.json"};
  for (const char* point : {"H10_D5", "H10_D6", "H10_D7"})
    for (const char* side : {"dem", "continuum", "compare"}) files.push_back(out / "points" / point / side / "summary.json");
  std::size_t nulls = 0;
  for (const fs::path& f : files) {
    const auto j = nlohmann::json::parse(read(f));
    ASSERT_TRUE(j.contains("provenance")) << f;
    EXPECT_TRUE(j["provenance"]["git_commit"].is_string()) << f;
    std::set<std::string> paths;
    null_paths(j, "", paths);
    nulls += paths.size();
    std::string warnings;
    for (const auto& w : j["warnings"]) {
      warnings += w.get<std::string>() + "\n";
      EXPECT_EQ(w.get<std::string>().find(silo::kUnexplainedNull), std::string::npos) << f << ": " << w;
    }
    for (const auto& p : paths) {
      // The path appears in a "null: " warning, followed by its separator.
      const bool named = warnings.find(" " + p + ":") != std::string::npos || warnings.find(" " + p + ",") != std::string::npos ||
                         warnings.find(" " + p + " (") != std::string::npos;
      EXPECT_TRUE(named) << f << ": null " << p << " has no warning; warnings:\n" << warnings;
    }
  }
  EXPECT_GT(nulls, 0u);  // the sweep does exercise the rule
  const auto dem = nlohmann::json::parse(read(out / "points" / "H10_D6" / "dem" / "summary.json"));
  const std::string text = dem["warnings"].dump();
  EXPECT_NE(text.find("null: sigma_yy_base_mean"), std::string::npos) << text;
  EXPECT_NE(text.find("3 d clear of the orifice corners and the side walls"), std::string::npos) << text;
  // The warnings also went to stderr.
  EXPECT_NE(first_.output.find("warning: point H = 10, D = 6 DEM: null: "), std::string::npos) << first_.output;
  // fields.h5 carries the provenance as root attributes.
  const fs::path h5 = out / "points" / "H10_D6" / "dem" / "fields.h5";
  const hid_t file = H5Fopen(h5.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0) << h5;
  for (const char* a : {"siloflow_version", "git_commit", "git_dirty", "build_type", "created_utc", "host"})
    EXPECT_GT(H5Aexists(file, a), 0) << a;
  H5Fclose(file);
  EXPECT_NE(read(out / "report.html").find("Provenance"), std::string::npos);
}

// A tiny sweep with [sweep.vary] (the grains' tangential damping at two values, D = 5, 6, 7): its
// points are named by the varied value, sweep.json records it, the fits and the comparison come
// per group, the report has the group table and figures; a second run runs nothing, and a point
// removed from disk is rerun alone and gives the same fits.
class VariedSweepRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fresh_dir_with_tiny_base("siloflow_varied_sweep_run_test");
    std::ofstream(dir_ / "varied.toml") << "[sweep]\nbase = \"base.toml\"\norifice = [5, 6, 7]\n"
                                           "[sweep.vary]\n\"contact.tangential_damping_ratio\" = [0.5, 2]\n";
    first_ = siloflow("sweep '" + (dir_ / "varied.toml").string() + "' --out '" + (dir_ / "out").string() +
                          "' -j 2",
                      dir_ / "first.log");
  }
  static nlohmann::json json(const fs::path& rel) { return nlohmann::json::parse(read(dir_ / "out" / rel)); }
  static fs::path dir_;
  static Invocation first_;
};
fs::path VariedSweepRun::dir_;
Invocation VariedSweepRun::first_;

TEST_F(VariedSweepRun, PointsGroupsAndReport) {
  ASSERT_EQ(first_.status, 0) << first_.output;
  const auto sweep = json("sweep.json");
  ASSERT_EQ(sweep["points"].size(), 6u);
  EXPECT_EQ(sweep["combine"], "product");
  EXPECT_EQ(sweep["vary"][0]["key"], "contact.tangential_damping_ratio");
  EXPECT_EQ(sweep["points"][0]["dir"], "points/H10_D5_tangential_damping_ratio_0.5");
  EXPECT_EQ(sweep["points"][5]["dir"], "points/H10_D7_tangential_damping_ratio_2");
  EXPECT_EQ(sweep["points"][5]["varied"], (nlohmann::json{{"contact.tangential_damping_ratio", 2.0}}));
  // The point ran with its value: its case.toml says so.
  EXPECT_NE(read(dir_ / "out" / "points" / "H10_D7_tangential_damping_ratio_2" / "case.toml")
                .find("tangential_damping_ratio = 2.0"),
            std::string::npos);
  const auto fits = json("compare/fits.json");
  ASSERT_EQ(fits["groups"].size(), 2u);
  for (std::size_t g = 0; g < 2; ++g) {
    const auto& b = fits["groups"][g]["beverloo"]["dem"];
    ASSERT_EQ(b.size(), 1u);
    EXPECT_EQ(b[0]["n_points"], 3);  // the group's three orifices, not six
    EXPECT_TRUE(b[0]["C_prime"]["value"].is_number()) << b[0].dump();
  }
  // Different damping, different flow: the two groups' fits differ.
  EXPECT_NE(fits["groups"][0]["beverloo"]["dem"][0]["C_prime"], fits["groups"][1]["beverloo"]["dem"][0]["C_prime"]);
  const auto cmp = json("compare/summary.json");
  ASSERT_EQ(cmp["groups"].size(), 2u);
  EXPECT_EQ(cmp["groups"][1]["varied"], (nlohmann::json{{"contact.tangential_damping_ratio", 2.0}}));
  EXPECT_TRUE(cmp["groups"][1]["C_prime"]["dem"]["value"].is_number());
  EXPECT_TRUE(cmp["groups"][1]["rheology"]["mu_s"].is_number());  // each group's mu(I) as run
  EXPECT_EQ(cmp["warnings"].dump().find(silo::kUnexplainedNull), std::string::npos) << cmp["warnings"].dump();
  EXPECT_EQ(fits["warnings"].dump().find(silo::kUnexplainedNull), std::string::npos) << fits["warnings"].dump();
  const std::string report = read(dir_ / "out" / "report.html");
  EXPECT_NE(report.find("Fits per group"), std::string::npos);
  EXPECT_NE(report.find("tangential_damping_ratio = 2"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir_ / "out" / "figures" / "groups_contact.tangential_damping_ratio.png"));
  // --dry-run lists each point's varied value and finds them all done.
  const Invocation dry = siloflow("sweep '" + (dir_ / "varied.toml").string() + "' --out '" +
                                      (dir_ / "out").string() + "' --dry-run",
                                  dir_ / "dry.log");
  ASSERT_EQ(dry.status, 0) << dry.output;
  EXPECT_NE(dry.output.find("H = 10, D = 6, contact.tangential_damping_ratio = 0.5, 1 run(s)"), std::string::npos)
      << dry.output;
  EXPECT_NE(dry.output.find("6 point(s), 6 done; 1 varied key(s) (product)"), std::string::npos) << dry.output;
}

TEST_F(VariedSweepRun, RestartRunsOnlyWhatIsMissing) {
  ASSERT_EQ(first_.status, 0) << first_.output;
  auto without_time = [](nlohmann::json j) {
    j.at("provenance").erase("created_utc");
    return j;
  };
  const auto fits_before = without_time(json("compare/fits.json"));
  const std::string args = "sweep '" + (dir_ / "varied.toml").string() + "' --out '" + (dir_ / "out").string() +
                           "' --no-report";
  const Invocation again = siloflow(args, dir_ / "again.log");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(again.output.find("started"), std::string::npos) << again.output;
  fs::remove_all(dir_ / "out" / "points" / "H10_D6_tangential_damping_ratio_2");
  const Invocation redo = siloflow(args, dir_ / "redo.log");
  ASSERT_EQ(redo.status, 0) << redo.output;
  EXPECT_NE(redo.output.find("point H = 10, D = 6, contact.tangential_damping_ratio = 2: DEM run 1/1 started"),
            std::string::npos) << redo.output;
  EXPECT_EQ(redo.output.find("damping_ratio = 0.5: DEM run"), std::string::npos) << redo.output;
  EXPECT_EQ(without_time(json("compare/fits.json")), fits_before);  // the same seed, the same runs
}

// `sweep --calibrated` of a varied sweep: one mu(I) from all groups' points, every point's
// calibrated continuum, and the calibrated comparison per group, in the report's group tables.
TEST_F(VariedSweepRun, CalibratedContinuumPerGroup) {
  ASSERT_EQ(first_.status, 0) << first_.output;
  std::vector<std::string> points;
  for (const char* D : {"5", "6", "7"})
    for (const char* r : {"0.5", "2"}) points.push_back(std::string("H10_D") + D + "_tangential_damping_ratio_" + r);
  const fs::path out = copy_with_fields(dir_ / "out", dir_ / "calibrated",
                                        [](unsigned k) { return silo::synthetic::synthetic_fields(k); }, points);
  const Invocation r = siloflow("sweep '" + (dir_ / "varied.toml").string() + "' --out '" + out.string() +
                                    "' --calibrated",
                                dir_ / "calibrated.log");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const auto& p : points)
    EXPECT_TRUE(fs::exists(out / "points" / p / "continuum_calibrated" / "summary.json")) << p;
  const auto cmp = nlohmann::json::parse(read(out / "compare" / "summary.json"));
  ASSERT_EQ(cmp["calibrated"]["groups"].size(), 2u) << cmp["calibrated"].dump();
  for (const auto& g : cmp["calibrated"]["groups"])
    EXPECT_TRUE(g["C_prime"]["continuum"]["value"].is_number()) << g.dump();
  EXPECT_EQ(cmp["calibrated"]["groups"][1]["varied"], cmp["groups"][1]["varied"]);
  EXPECT_NE(read(out / "report.html").find("DEM against the continuum with the DEM-calibrated mu(I):"),
            std::string::npos);
}

}  // namespace
