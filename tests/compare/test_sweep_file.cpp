// Sweep files (compare/sweep/sweep_file.hpp): every invalid input is a CaseError naming the sweep
// file and the key; a valid file gives the product of the lists with each point's case; the
// command line exits with code 2 and writes nothing for an invalid sweep.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "compare/case/case_file.hpp"
#include "compare/sweep/sweep_file.hpp"

namespace silo {
namespace {

namespace fs = std::filesystem;

class SweepFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / "siloflow_sweep_file_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "cases");
    fs::create_directories(dir_ / "sweeps");
    std::ofstream(dir_ / "cases" / "base.toml") << "[silo]\nwidth = 40.0\norifice = 14.0\nfill_height = 50.0\n";
    std::ofstream(dir_ / "cases" / "fixed_count.toml") << "[grains]\ncount = 500\n";
  }
  fs::path file() const { return dir_ / "sweeps" / "s.toml"; }  // base paths are relative to it

  // Expects a CaseError naming the sweep file and `key`.
  void expect_error(const std::string& text, const std::string& key) {
    try {
      (void)parse_sweep(text, file());
      ADD_FAILURE() << "no error for:\n" << text;
    } catch (const CaseError& e) {
      EXPECT_EQ(e.file(), file().string()) << e.what();
      EXPECT_EQ(e.key(), key) << e.what();
    }
  }
  fs::path dir_;
};

TEST_F(SweepFile, ValidSweepIsTheProductOfTheLists) {
  const auto s = parse_sweep("[sweep]\nbase = \"../cases/base.toml\"\norifice = [9, 10.5]\n"
                             "fill_height = [100, 50]\nset = [\"dem.runs=3\"]\ncontinuum = false\n", file());
  EXPECT_EQ(s.name, "s");
  EXPECT_FALSE(s.continuum);
  ASSERT_EQ(s.points.size(), 4u);
  EXPECT_EQ(s.points[0].dir, "points/H100_D9");
  EXPECT_EQ(s.points[1].dir, "points/H100_D10.5");
  EXPECT_EQ(s.points[3].dir, "points/H50_D10.5");
  EXPECT_DOUBLE_EQ(s.points[1].c.silo.orifice, 10.5);
  EXPECT_DOUBLE_EQ(s.points[1].c.silo.fill_height, 100);
  EXPECT_EQ(s.points[1].c.dem.runs, 3);
  EXPECT_DOUBLE_EQ(s.points[1].c.silo.width, 40);
  EXPECT_EQ(s.points[1].c.name, "s_H100_D10.5");
}

TEST_F(SweepFile, OneListTakesTheOtherValueFromTheBase) {
  const auto s = parse_sweep("[sweep]\nbase = \"../cases/base.toml\"\nfill_height = [50, 100, 150]\n", file());
  ASSERT_EQ(s.points.size(), 3u);
  EXPECT_TRUE(s.continuum);
  EXPECT_TRUE(s.dem);
  for (const auto& p : s.points) EXPECT_DOUBLE_EQ(p.orifice, 14);
}

TEST_F(SweepFile, ContinuumOnlySweep) {
  const auto s = parse_sweep("[sweep]\nbase = \"../cases/base.toml\"\norifice = [9, 10]\ndem = false\n", file());
  EXPECT_FALSE(s.dem);
  EXPECT_TRUE(s.continuum);
  EXPECT_EQ(s.points.size(), 2u);
}

TEST_F(SweepFile, InvalidInputNamesTheFileAndTheKey) {
  const std::string base = "[sweep]\nbase = \"../cases/base.toml\"\n";
  expect_error(base + "orifice = [9]\nfrobnicate = 1\n", "sweep.frobnicate");  // unknown key
  expect_error(base + "orifice = \"9\"\n", "sweep.orifice");                   // wrong type
  expect_error(base + "orifice = [9, \"10\"]\n", "sweep.orifice[1]");          // wrong element type
  expect_error(base + "orifice = []\n", "sweep.orifice");                      // empty list
  expect_error(base + "fill_height = [50, 50]\n", "sweep.fill_height[1]");     // repeated
  expect_error(base + "fill_height = [-5]\n", "sweep.fill_height[0]");         // out of range
  expect_error(base + "orifice = [9]\ncontinuum = 1\n", "sweep.continuum");    // wrong type
  expect_error(base + "orifice = [9]\ndem = \"no\"\n", "sweep.dem");            // wrong type
  expect_error(base + "orifice = [9]\ndem = false\ncontinuum = false\n", "sweep.dem");  // nothing to run
  expect_error(base + "orifice = [9]\ndem = false\ncalibrated = true\n", "sweep.calibrated");  // needs the DEM
  expect_error(base + "orifice = [9]\nset = \"dem.runs=2\"\n", "sweep.set");   // not an array
  expect_error(base + "orifice = [9]\nset = [\"dem.rnus=2\"]\n", "sweep.set"); // unknown case key
  expect_error(base, "sweep.orifice");                                         // nothing swept
  expect_error(base + "orifice = [50]\n", "sweep.orifice");                    // point invalid: D >= W
  expect_error("[sweep]\norifice = [9]\n", "sweep.base");                      // no base
  expect_error("[sweep]\nbase = \"../cases/nope.toml\"\norifice = [9]\n", "sweep.base");
  expect_error("[sweep]\nbase = \"../cases/fixed_count.toml\"\nfill_height = [50, 100]\n",
               "sweep.fill_height");                                           // N fixed
  expect_error("orifice = [9]\n" + base, "orifice");                           // top-level key
  expect_error(base + "orifice = [9]\n[dem]\nruns = 2\n", "dem");              // other section
  expect_error("[sweep\n", "line 1, column 7");                                // TOML syntax
}

TEST_F(SweepFile, CommandLineExitsWithCode2AndWritesNothing) {
  fs::create_directories(file().parent_path());
  std::ofstream(file()) << "[sweep]\nbase = \"../cases/base.toml\"\norifice = [9]\ntypo = true\n";
  const auto out = dir_ / "out";
  const std::string cmd = std::string(SILOFLOW_BINARY_DIR) + "/bin/siloflow sweep '" + file().string() +
                          "' --out '" + out.string() + "' 2>/dev/null";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace silo
