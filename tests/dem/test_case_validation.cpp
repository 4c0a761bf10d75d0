// Every validation rule of the case file gives a CaseError naming the file and the key (issue 2);
// the command line turns it into exit code 2 and writes nothing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "compare/case/case_file.hpp"
#include "dem/dem_run.hpp"

namespace silo {
namespace {

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Parses and validates like the CLI; returns the error's key, or "" when the case is valid.
std::string error_key(const std::string& toml, const std::vector<std::string>& overrides = {}) {
  try {
    const Case c = parse_case(toml, "test.toml", overrides);
    dem::validate(c);
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find(e.key()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(e.file()), std::string::npos) << e.what();
    return e.key();
  }
  return "";
}

TEST(CaseFile, DefaultsAreValidAndRoundTrip) {
  EXPECT_EQ(error_key(""), "");
  const Case c = parse_case("[silo]\norifice = 10\n", "round.toml");
  const Case again = parse_case(case_to_toml(c), "again.toml");
  EXPECT_EQ(case_to_json(again)["silo"], case_to_json(c)["silo"]);
  EXPECT_EQ(case_to_json(again)["dem"], case_to_json(c)["dem"]);
  EXPECT_EQ(again.silo.orifice, 10.0);
}

TEST(CaseFile, UnknownKeysSectionsAndTopLevelKeys) {
  EXPECT_EQ(error_key("[silo]\nwidht = 40\n"), "silo.widht");
  EXPECT_EQ(error_key("[silos]\nwidth = 40\n"), "silos");
  EXPECT_EQ(error_key("width = 40\n"), "width");
  EXPECT_EQ(error_key("[case]\ntitle = \"x\"\n"), "case.title");
}

TEST(CaseFile, WrongTypes) {
  EXPECT_EQ(error_key("[silo]\nwidth = \"wide\"\n"), "silo.width");
  EXPECT_EQ(error_key("[dem]\nruns = 2.5\n"), "dem.runs");
  EXPECT_EQ(error_key("[contact]\nclip_attraction = 1\n"), "contact.clip_attraction");
  EXPECT_EQ(error_key("[continuum]\nwall = 3\n"), "continuum.wall");
  // An integer where a real is expected is accepted.
  EXPECT_EQ(error_key("[silo]\nwidth = 40\n"), "");
}

TEST(CaseFile, OutOfRangeValues) {
  EXPECT_EQ(error_key("[silo]\nwidth = -1.0\n"), "silo.width");
  EXPECT_EQ(error_key("[silo]\nfill_height = 0.0\n"), "silo.fill_height");
  EXPECT_EQ(error_key("[silo]\norifice = -2.0\n"), "silo.orifice");
  EXPECT_EQ(error_key("[contact]\nrestitution = 0.0\n"), "contact.restitution");
  EXPECT_EQ(error_key("[contact]\nrestitution = 1.2\n"), "contact.restitution");
  EXPECT_EQ(error_key("[contact]\nwall_restitution = 1.01\n"), "contact.wall_restitution");
  EXPECT_EQ(error_key("[contact]\nfriction = -0.1\n"), "contact.friction");
  // -1 is the "grains' ratio" mark; other negatives are out of range
  EXPECT_EQ(error_key("[contact]\nwall_tangential_damping_ratio = -0.5\n"), "contact.wall_tangential_damping_ratio");
  EXPECT_EQ(error_key("[contact]\nwall_tangential_damping_ratio = -1.0\n"), "");
  EXPECT_EQ(error_key("[contact]\nwall_tangential_damping_ratio = 0.0\n"), "");
  EXPECT_EQ(error_key("[contact]\nstiffness = 0.0\n"), "contact.stiffness");
  EXPECT_EQ(error_key("[grains]\npolydispersity = 1.0\n"), "grains.polydispersity");
  EXPECT_EQ(error_key("[grains]\ncount = -5\n"), "grains.count");
  EXPECT_EQ(error_key("[dem]\nruns = 0\n"), "dem.runs");
  EXPECT_EQ(error_key("[dem]\ndt = 0.0\n"), "dem.dt");
  EXPECT_EQ(error_key("[continuum]\nwall = \"sticky\"\n"), "continuum.wall");
  EXPECT_EQ(error_key("[rheology]\nregularisation = \"none\"\n"), "rheology.regularisation");
  EXPECT_EQ(error_key("[continuum]\ncfl = 1.5\n"), "continuum.cfl");
  // The wall laws (continuum/wall_law.hpp): u_c > 0, mu_w >= 0, a known law.
  EXPECT_EQ(error_key("[continuum]\nwall = \"slippy\"\n"), "continuum.wall");
  EXPECT_EQ(error_key("[continuum]\nwall = \"rate_dependent\"\nwall_slip_velocity = 0.0\n"),
            "continuum.wall_slip_velocity");
  EXPECT_EQ(error_key("[continuum]\nwall_slip_velocity = -0.1\n"), "continuum.wall_slip_velocity");
  EXPECT_EQ(error_key("[continuum]\nwall_friction_limit = -0.1\n"), "continuum.wall_friction_limit");
  EXPECT_EQ(error_key("[continuum]\nwall = \"rate_dependent\"\nwall_slip_velocity = 0.05\n"), "");
  // The coarse-graining kernels (dem/cg_kernel.hpp): a known name, positive widths, a Gaussian
  // cutoff of at least one sigma.
  EXPECT_EQ(error_key("[coarse_graining]\nkernel = \"box\"\n"), "coarse_graining.kernel");
  EXPECT_EQ(error_key("[coarse_graining]\nkernel = 1\n"), "coarse_graining.kernel");
  EXPECT_EQ(error_key("[coarse_graining]\nlucy_cutoff = 0.0\n"), "coarse_graining.lucy_cutoff");
  EXPECT_EQ(error_key("[coarse_graining]\ngaussian_sigma = -0.5\n"), "coarse_graining.gaussian_sigma");
  EXPECT_EQ(error_key("[coarse_graining]\ngaussian_cutoff = 0.5\n"), "coarse_graining.gaussian_cutoff");
  EXPECT_EQ(error_key("", {"coarse_graining.kernel=gauss"}), "coarse_graining.kernel");
  for (const char* k : {"heaviside", "lucy", "gaussian"})
    EXPECT_EQ(error_key(std::string("[coarse_graining]\nkernel = \"") + k + "\"\n"), "") << k;
}

TEST(CaseFile, CrossFieldRules) {
  EXPECT_EQ(error_key("[silo]\nwidth = 40.0\norifice = 40.0\n"), "silo.orifice");
  EXPECT_EQ(error_key("[silo]\norifice = 1.5\n"), "silo.orifice");  // narrower than a grain pair
  EXPECT_EQ(error_key("[silo]\norifice = 0.0\n"), "");             // closed silo
  EXPECT_EQ(error_key("[rheology]\nmu_s = 0.7\n"), "rheology.mu_2");
  EXPECT_EQ(error_key("[rheology]\neta_min = 1e5\n"), "rheology.eta_max");
  EXPECT_EQ(error_key("[dem]\nblock_time = 100.0\n"), "dem.block_time");
  EXPECT_EQ(error_key("[dem]\nsample_interval = 100.0\n"), "dem.sample_interval");
}

TEST(CaseFile, TimeStepAgainstTheShortestContact) {
  // Shortest contact: two of the smallest grains (d = 0.9), t_c = 1.997e-3, so dt <= 1.997e-4.
  EXPECT_EQ(error_key("[dem]\ndt = 1.9e-4\n"), "");
  EXPECT_EQ(error_key("[dem]\ndt = 2.1e-4\n"), "dem.dt");
  // Softer contacts allow longer steps.
  EXPECT_EQ(error_key("[dem]\ndt = 4e-4\n[contact]\nstiffness = 1e5\n"), "");
}

TEST(CaseFile, OverridesFromTheCommandLine) {
  const Case c = parse_case("", "o.toml", {"silo.orifice=9", "continuum.wall=no_slip",
                                           "continuum.petsc.ksp_type=cg", "dem.runs=3"});
  EXPECT_EQ(c.silo.orifice, 9.0);
  EXPECT_EQ(c.continuum.wall, "no_slip");
  EXPECT_EQ(c.petsc_options.at("ksp_type"), "cg");
  EXPECT_EQ(c.dem.runs, 3);
  EXPECT_EQ(error_key("", {"silo.orifice"}), "silo.orifice");
  EXPECT_EQ(error_key("", {"silo.hole=3"}), "silo.hole");
  EXPECT_EQ(error_key("", {"dem.runs=many"}), "dem.runs");
}

TEST(CaseFile, SyntaxErrorsNameTheLine) {
  try {
    parse_case("[silo\nwidth = 1\n", "bad.toml");
    FAIL() << "no error";
  } catch (const CaseError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("line 1"), std::string::npos) << e.what();
  }
}

TEST(CaseFile, SchemaDocumentsEveryKey) {
  // docs/cases.md must mention every key of the schema with its section.
  const auto doc = std::filesystem::path(SILOFLOW_SOURCE_DIR) / "docs" / "cases.md";
  ASSERT_TRUE(std::filesystem::exists(doc)) << "docs/cases.md is missing";
  const std::string text = read_text(doc);
  for (const auto& k : case_schema())
    EXPECT_NE(text.find("`" + k.section + "." + k.key + "`"), std::string::npos)
        << k.section << "." << k.key << " is not documented in docs/cases.md";
}

TEST(CommandLine, InvalidCaseExitsWithTwoAndWritesNothing) {
  const auto dir = std::filesystem::temp_directory_path() / "siloflow_invalid_case_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    std::ofstream bad(dir / "bad.toml");
    bad << "[contact]\nrestitution = 1.5\n";
  }
  const std::string exe = std::string(SILOFLOW_BINARY_DIR) + "/bin/siloflow";
  const std::string cmd = exe + " dem " + (dir / "bad.toml").string() + " --out " +
                          (dir / "out").string() + " 2> " + (dir / "err.txt").string();
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  const std::string msg = read_text(dir / "err.txt");
  EXPECT_NE(msg.find("contact.restitution"), std::string::npos) << msg;
  EXPECT_NE(msg.find("bad.toml"), std::string::npos) << msg;
  const int missing = std::system((exe + " check /nonexistent/case.toml 2>/dev/null").c_str());
  EXPECT_EQ(WEXITSTATUS(missing), 2);
  const int unknown_flag = std::system((exe + " dem --frobnicate 2>/dev/null").c_str());
  EXPECT_EQ(WEXITSTATUS(unknown_flag), 2);
  {
    std::ofstream bad(dir / "wall.toml");
    bad << "[continuum]\nwall = \"rate_dependent\"\nwall_slip_velocity = -1.0\n";
  }
  const int wall = std::system((exe + " continuum " + (dir / "wall.toml").string() + " --out " +
                                (dir / "out").string() + " 2> " + (dir / "err2.txt").string()).c_str());
  EXPECT_EQ(WEXITSTATUS(wall), 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  const std::string wall_msg = read_text(dir / "err2.txt");
  EXPECT_NE(wall_msg.find("continuum.wall_slip_velocity"), std::string::npos) << wall_msg;
  // fit-wall on a directory that is no result: exit 2 naming it.
  const int fit = std::system((exe + " fit-wall " + (dir / "nothing").string() + " 2> " +
                               (dir / "err3.txt").string()).c_str());
  EXPECT_EQ(WEXITSTATUS(fit), 2);
  EXPECT_NE(read_text(dir / "err3.txt").find("nothing"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace silo
