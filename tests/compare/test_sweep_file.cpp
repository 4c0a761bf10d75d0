// Sweep files (compare/sweep/sweep_file.hpp): every invalid input is a CaseError naming the sweep
// file and the key; a valid file gives the product of the lists with each point's case; the
// command line exits with code 2 and writes nothing for an invalid sweep. `--dry-run -np P` prints
// the largest-first assignment of the DEM runs to P ranks and the expected makespan; -np without
// --dry-run, or below 1, exits with code 2 naming it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "compare/case/case_file.hpp"
#include "compare/sweep/sweep_file.hpp"
#include "run_program.hpp"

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

// [sweep.vary]: the product of the varied keys' lists (the last key fastest), each combination
// outside the fill heights and orifices; names with the keys' leaves; values typed by the schema.
TEST_F(SweepFile, VariedKeysAreAProductByDefault) {
  const auto s = parse_sweep("[sweep]\nbase = \"../cases/base.toml\"\norifice = [9, 10]\n"
                             "[sweep.vary]\n\"contact.tangential_damping_ratio\" = [0.3, 1, 3]\n"
                             "\"rheology.model\" = [\"mu_of_I\", \"nonlocal\"]\n", file());
  ASSERT_EQ(s.vary.size(), 2u);
  EXPECT_EQ(s.combine, "product");
  EXPECT_EQ(s.vary[0].key, "contact.tangential_damping_ratio");  // the file's order
  EXPECT_EQ(s.vary[0].label, "tangential_damping_ratio");
  EXPECT_TRUE(s.vary[0].values[1].is_number_float());  // 1 is a real for a real key
  ASSERT_EQ(s.points.size(), 3u * 2u * 2u);
  EXPECT_EQ(s.points[0].dir, "points/H50_D9_tangential_damping_ratio_0.3_model_mu_of_I");
  EXPECT_EQ(s.points[1].dir, "points/H50_D10_tangential_damping_ratio_0.3_model_mu_of_I");
  EXPECT_EQ(s.points[2].dir, "points/H50_D9_tangential_damping_ratio_0.3_model_nonlocal");
  EXPECT_EQ(s.points[4].dir, "points/H50_D9_tangential_damping_ratio_1_model_mu_of_I");
  const auto& p = s.points[11];
  EXPECT_DOUBLE_EQ(p.c.contact.tangential_damping_ratio, 3);
  EXPECT_EQ(p.c.rheology.model, "nonlocal");
  EXPECT_DOUBLE_EQ(p.orifice, 10);
  EXPECT_EQ(p.varied, (nlohmann::json{{"contact.tangential_damping_ratio", 3.0}, {"rheology.model", "nonlocal"}}));
  EXPECT_EQ(p.c.name, "s_H50_D10_tangential_damping_ratio_3_model_nonlocal");
}

TEST_F(SweepFile, ZippedKeysTakeTheIthValueOfEach) {
  // Dotted keys (unquoted) are the same keys as quoted ones.
  const auto s = parse_sweep("[sweep]\nbase = \"../cases/base.toml\"\n"
                             "[sweep.vary]\ncombine = \"zip\"\ncontact.tangential_damping_ratio = [0.3, 10]\n"
                             "contact.wall_tangential_damping_ratio = [1, 0.5]\n", file());
  EXPECT_EQ(s.combine, "zip");
  ASSERT_EQ(s.points.size(), 2u);  // no orifice or fill-height list: the base's D and H
  EXPECT_EQ(s.points[1].dir, "points/H50_D14_tangential_damping_ratio_10_wall_tangential_damping_ratio_0.5");
  EXPECT_DOUBLE_EQ(s.points[1].c.contact.tangential_damping_ratio, 10);
  EXPECT_DOUBLE_EQ(s.points[1].c.contact.wall_tangential_damping_ratio, 0.5);
  EXPECT_DOUBLE_EQ(s.points[0].c.contact.wall_tangential_damping_ratio, 1);
}

// sweep.cross: the fill heights at one orifice and the orifices at one fill height (the paper's
// Janssen and Beverloo arms), not their product; the shared point once.
TEST_F(SweepFile, CrossMakesTwoArms) {
  const auto s = parse_sweep("[sweep]\nbase = \"../cases/base.toml\"\norifice = [9, 11, 14]\n"
                             "fill_height = [50, 150, 250]\ncross = {orifice = 14, fill_height = 250}\n"
                             "[sweep.vary]\n\"contact.friction\" = [0.3, 0.5]\n", file());
  ASSERT_EQ(s.points.size(), 2u * 5u);
  const std::vector<std::string> dirs{"H50_D14", "H150_D14", "H250_D14", "H250_D9", "H250_D11"};
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(s.points[k].dir, "points/" + dirs[k] + "_friction_0.3");
  EXPECT_EQ(s.points[9].dir, "points/H250_D11_friction_0.5");
  const std::string base = "[sweep]\nbase = \"../cases/base.toml\"\norifice = [9]\n";
  expect_error(base + "cross = {orifice = 14, fill_height = 250}\n", "sweep.cross");  // one list only
  expect_error(base + "fill_height = [50]\ncross = {orifice = 14}\n", "sweep.cross");
  expect_error(base + "fill_height = [50]\ncross = {orifice = 14, fill_height = -1}\n", "sweep.cross.fill_height");
  expect_error(base + "fill_height = [50]\ncross = {orifice = 14, H = 1}\n", "sweep.cross.H");
  expect_error(base + "fill_height = [50]\ncross = [14, 250]\n", "sweep.cross");
}

TEST_F(SweepFile, KeysSharingALeafAreNamedWithTheirSection) {
  const auto s = parse_sweep("[sweep]\nbase = \"../cases/base.toml\"\n[sweep.vary]\n"
                             "\"silo.width\" = [40]\n\"coarse_graining.width\" = [1, 2]\n", file());
  EXPECT_EQ(s.points[1].dir, "points/H50_D14_silo_width_40_coarse_graining_width_2");
}

TEST_F(SweepFile, InvalidVariedValuesNameTheKeyAndTheValue) {
  const std::string base = "[sweep]\nbase = \"../cases/base.toml\"\norifice = [9]\n[sweep.vary]\n";
  auto expect_vary_error = [&](const std::string& vary, const std::string& key, const std::string& text,
                               const std::vector<std::string>& extra = {}) {
    try {
      (void)parse_sweep(base + vary, file(), extra);
      ADD_FAILURE() << "no error for:\n" << vary;
    } catch (const CaseError& e) {
      EXPECT_EQ(e.file(), file().string()) << e.what();
      EXPECT_EQ(e.key(), key) << e.what();
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  const std::string tdr = "\"contact.tangential_damping_ratio\"";
  expect_vary_error(tdr + " = [1, -1]\n", "sweep.vary.contact.tangential_damping_ratio[1]",
                    "contact.tangential_damping_ratio = -1: value -1 is outside the allowed range [0, inf)");
  expect_vary_error(tdr + " = [\"x\"]\n", "sweep.vary.contact.tangential_damping_ratio[0]",
                    "contact.tangential_damping_ratio = 'x': expected a real, got a string");
  expect_vary_error("\"rheology.model\" = [\"mu_of_X\"]\n", "sweep.vary.rheology.model[0]", "\"mu_of_X\" is not one of");
  expect_vary_error("\"dem.runs\" = [2.5]\n", "sweep.vary.dem.runs[0]", "dem.runs = 2.5: expected a");
  expect_vary_error("\"contact.nope\" = [1]\n", "sweep.vary.contact.nope[0]", "'contact.nope' is not a case key");
  expect_vary_error(tdr + " = [1, 1.0]\n", "sweep.vary.contact.tangential_damping_ratio[1]", "is repeated");
  expect_vary_error(tdr + " = []\n", "sweep.vary.contact.tangential_damping_ratio", "empty");
  expect_vary_error(tdr + " = 1\n", "sweep.vary.contact.tangential_damping_ratio", "expected an array");
  expect_vary_error("\"silo.orifice\" = [9, 10]\n", "sweep.vary.silo.orifice", "sweep.orifice");
  expect_vary_error("\"silo.fill_height\" = [50]\n", "sweep.vary.silo.fill_height", "sweep.fill_height");
  expect_vary_error("combine = \"cross\"\n" + tdr + " = [1]\n", "sweep.vary.combine", "\"cross\"");
  expect_vary_error("combine = \"zip\"\n" + tdr + " = [1, 2]\n\"contact.friction\" = [0.5]\n",
                    "sweep.vary.combine", "equal length");
  expect_vary_error("combine = \"zip\"\n", "sweep.vary", "names no case key");
  // A point whose case is invalid only with its varied value: named by the varied key.
  expect_vary_error("\"dem.block_time\" = [1, 1000]\n", "sweep.vary.dem.block_time", "dem.block_time = 1000");
  // Varied and set at once: refused, whichever sets it.
  expect_vary_error(tdr + " = [1]\n", "sweep.vary.contact.tangential_damping_ratio", "--set",
                    {"contact.tangential_damping_ratio=2"});
  try {
    (void)parse_sweep("[sweep]\nbase = \"../cases/base.toml\"\nset = [\"contact.friction = 0.3\"]\n"
                      "[sweep.vary]\n\"contact.friction\" = [0.5]\n", file());
    ADD_FAILURE() << "a key both set and varied was accepted";
  } catch (const CaseError& e) {
    EXPECT_EQ(e.key(), "sweep.vary.contact.friction");
    EXPECT_NE(std::string(e.what()).find("sweep.set"), std::string::npos) << e.what();
  }
}

TEST_F(SweepFile, InvalidVariedValueOnTheCommandLineExitsWithCode2NamingIt) {
  fs::create_directories(file().parent_path());
  std::ofstream(file()) << "[sweep]\nbase = \"../cases/base.toml\"\norifice = [9]\n[sweep.vary]\n"
                           "\"contact.wall_tangential_damping_ratio\" = [0.3, -2]\n";
  const auto out = dir_ / "out_vary";
  const auto log = dir_ / "vary.log";
  const std::string cmd = std::string(SILOFLOW_BINARY_DIR) + "/bin/siloflow sweep '" + file().string() +
                          "' --out '" + out.string() + "' > '" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_FALSE(fs::exists(out));
  std::ifstream in(log);
  std::ostringstream buf;
  buf << in.rdbuf();
  const std::string text = buf.str();
  EXPECT_NE(text.find("sweep.vary.contact.wall_tangential_damping_ratio[1]"), std::string::npos) << text;
  EXPECT_NE(text.find("= -2"), std::string::npos) << text;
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

TEST_F(SweepFile, DryRunPrintsTheAssignmentOfTheRunsToTheRanks) {
  // H = 100 holds twice the grains of H = 50 (4300 against 2150), so its runs go out first: the
  // six H = 100 runs give each of 3 ranks two, then the six H = 50 runs two more each.
  fs::create_directories(file().parent_path());
  std::ofstream(file()) << "[sweep]\nbase = \"../cases/base.toml\"\norifice = [9, 10]\nfill_height = [50, 100]\n"
                           "set = [\"dem.runs=3\"]\n";
  const auto out = dir_ / "out_dry";
  const auto dry = testing::siloflow("sweep '" + file().string() + "' --out '" + out.string() + "' --dry-run -np 3",
                                     dir_ / "dry.log");
  ASSERT_EQ(dry.status, 0) << dry.output;
  EXPECT_NE(dry.output.find("H = 100, D = 9, 3 run(s) of 4300 grains"), std::string::npos) << dry.output;
  EXPECT_NE(dry.output.find("DEM runs to do: 12,"), std::string::npos) << dry.output;
  EXPECT_NE(dry.output.find("assignment over 3 rank(s) x 1 thread(s)"), std::string::npos) << dry.output;
  EXPECT_NE(dry.output.find("rank 0: H100_D9 run 1, H100_D10 run 1, H50_D9 run 1, H50_D10 run 1  (4 run(s)"),
            std::string::npos)
      << dry.output;
  EXPECT_NE(dry.output.find("rank 2: H100_D9 run 3, H100_D10 run 3, H50_D9 run 3, H50_D10 run 3"), std::string::npos)
      << dry.output;
  EXPECT_NE(dry.output.find("expected makespan: "), std::string::npos) << dry.output;
  EXPECT_FALSE(fs::exists(out));
  // More ranks than runs: the idle ones are counted, the makespan is one H = 100 run.
  const auto wide = testing::siloflow("sweep '" + file().string() + "' --out '" + out.string() + "' --dry-run -np 20",
                                      dir_ / "wide.log");
  ASSERT_EQ(wide.status, 0) << wide.output;
  EXPECT_NE(wide.output.find("8 rank(s) without a DEM run"), std::string::npos) << wide.output;
}

TEST_F(SweepFile, RanksOptionNeedsTheDryRunAndOneRankAtLeast) {
  fs::create_directories(file().parent_path());
  std::ofstream(file()) << "[sweep]\nbase = \"../cases/base.toml\"\norifice = [9]\n";
  const auto out = dir_ / "out_np";
  for (const std::string& args : {std::string("-np 4"), std::string("--dry-run -np 0"), std::string("--dry-run -np -2")}) {
    const auto r = testing::siloflow("sweep '" + file().string() + "' --out '" + out.string() + "' " + args,
                                     dir_ / "np.log");
    EXPECT_EQ(r.status, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find("-np"), std::string::npos) << args << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  const auto alone = testing::siloflow("sweep '" + file().string() + "' --out '" + out.string() + "' -np 4",
                                       dir_ / "np.log");
  EXPECT_NE(alone.output.find("--dry-run"), std::string::npos) << alone.output;
}

}  // namespace
}  // namespace silo
