// `siloflow sweep` end to end on a tiny sweep (W = 16, H = 10, D = 5, 6, 7, windows of a few time
// units, the continuum on a coarse grid for a few time units): it writes sweep.json, fits.json and
// compare/summary.json in the format of docs/outputs.md section 6; a second invocation runs
// nothing and writes the same fits.json; a sweep file whose points differ from what is on disk is
// refused with exit code 2.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Invocation {
  int status = -1;
  std::string output;
};

Invocation siloflow(const std::string& args, const fs::path& log) {
  const std::string cmd = std::string(SILOFLOW_BINARY_DIR) + "/bin/siloflow " + args + " > '" +
                          log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read(log)};
}

class SweepRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / "siloflow_sweep_run_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "base.toml") << "[silo]\nwidth = 16.0\norifice = 6.0\nfill_height = 10.0\n"
                                         "[dem]\nsettle_time = 5.0\ntransient_time = 2.0\n"
                                         "average_time = 4.0\nsample_interval = 0.25\nblock_time = 1.0\n"
                                         "[continuum]\ncell_size = 0.5\nt_max = 4.0\n";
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
  EXPECT_EQ(read(dir_ / "out" / "compare" / "fits.json"), fits_first_);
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

}  // namespace
