// `run --calibrated --target discharge` and `sweep --calibrated --target discharge` through the
// program on a tiny silo (W = 16, H = 10, ~160 grains, a DEM of seconds), and `[rheology] from`:
// a calibration's rheology.toml applied to a case, under the case's own keys, and its errors;
// `reanalyse` of the calibrated run keeps its calibrated comparison and verdict, recomputed.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>

#include <nlohmann/json.hpp>

#include "compare/case/case_file.hpp"
#include "compare/io/null_warnings.hpp"
#include "tests/compare/run_program.hpp"

namespace fs = std::filesystem;
using silo::testing::read;
using silo::testing::siloflow;

namespace {

// A fresh folder named after the test and the build (worktrees share /tmp).
fs::path fresh(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("siloflow_calibrated_run_" + name + "_" + std::to_string(std::hash<std::string>{}(SILOFLOW_BINARY_DIR) % 1000000));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

const char* kTinyCase =
    "[silo]\nwidth = 16.0\norifice = 6.0\nfill_height = 10.0\n"
    "[dem]\nsettle_time = 5.0\ntransient_time = 2.0\naverage_time = 4.0\nsample_interval = 0.25\nblock_time = 1.0\n"
    "[continuum]\ncell_size = 0.5\n";

}  // namespace

TEST(RheologyFrom, AppliesTheFileUnderTheCasesOwnKeys) {
  const fs::path dir = fresh("from");
  fs::create_directories(dir / "cal" / "calibration" / "nonlocal");
  std::ofstream(dir / "cal" / "calibration" / "nonlocal" / "rheology.toml")
      << "# a calibration\n[rheology]\nmodel = \"nonlocal\"\nmu_s = 0.3\nmu_2 = 0.7\nnonlocal_A = 0.9\n";
  // A directory names its rheology.toml; the path is relative to the case file.
  std::ofstream(dir / "case.toml") << "[rheology]\nfrom = \"cal/calibration/nonlocal\"\nmu_2 = 0.8\n";
  const silo::Case c = silo::load_case(dir / "case.toml");
  EXPECT_EQ(c.rheology.model, "nonlocal");
  EXPECT_DOUBLE_EQ(c.rheology.mu_s, 0.3);
  EXPECT_DOUBLE_EQ(c.rheology.nonlocal_A, 0.9);
  EXPECT_DOUBLE_EQ(c.rheology.mu_2, 0.8) << "the case's own key wins over the file's";
  EXPECT_DOUBLE_EQ(silo::load_case(dir / "case.toml", {"rheology.nonlocal_A=0.5"}).rheology.nonlocal_A, 0.5)
      << "--set wins too";
  // The case as run holds the applied values, not `from`: case.toml reads back without the file.
  EXPECT_EQ(silo::case_to_toml(c).find("from"), std::string::npos);
  EXPECT_TRUE(silo::same_case_text(silo::case_to_toml(c), c));
}

TEST(RheologyFrom, AMissingFileOrAForeignKeyIsACaseErrorNamingTheKeyAndTheFile) {
  const fs::path dir = fresh("from_errors");
  auto error_of = [&](const std::string& block) -> std::string {
    std::ofstream(dir / "block.toml") << block;
    std::ofstream(dir / "case.toml") << "[rheology]\nfrom = \"block.toml\"\n";
    try {
      (void)silo::load_case(dir / "case.toml");
    } catch (const silo::CaseError& e) {
      EXPECT_EQ(e.key(), "rheology.from");
      return e.what();
    }
    return "no error";
  };
  for (const char* bad : {"[rheology]\nmu_s = 0.3\n[continuum]\ncell_size = 1.0\n", "[rheology]\nnot_a_key = 1\n",
                                 "[rheology]\nmu_s = -1\n", "[rheology]\nfrom = \"other.toml\"\n"}) {
    const std::string msg = error_of(bad);
    EXPECT_NE(msg.find("rheology.from"), std::string::npos) << bad << ": " << msg;
    EXPECT_NE(msg.find("block.toml"), std::string::npos) << bad << ": " << msg;
  }
  std::ofstream(dir / "missing.toml") << "[rheology]\nfrom = \"nowhere/rheology.toml\"\n";
  const auto r = siloflow("check '" + (dir / "missing.toml").string() + "'", dir / "missing.log");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("rheology.from"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("nowhere/rheology.toml"), std::string::npos) << r.output;
  const auto keys = siloflow("keys", dir / "keys.log");
  EXPECT_NE(keys.output.find("rheology.from"), std::string::npos);
}

TEST(CalibratedRun, DischargeTargetSolvesTheCalibratedContinuumAndComparesIt) {
  const fs::path dir = fresh("run");
  std::ofstream(dir / "tiny.toml") << kTinyCase;
  const fs::path out = dir / "out";
  const auto r = siloflow("run '" + (dir / "tiny.toml").string() + "' --out '" + out.string() +
                              "' --calibrated --target discharge",
                          dir / "run.log");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* f : {"continuum/summary.json", "continuum_calibrated/summary.json", "continuum_calibrated/fields.h5",
                        "calibration/mu_of_I/discharge.json", "calibration/mu_of_I/rheology.toml", "report.html"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto cmp = nlohmann::json::parse(read(out / "compare" / "summary.json"));
  // The literature comparison stays; the calibrated one has the same shape beside it.
  EXPECT_EQ(cmp["rheology"]["source"], "the case's [rheology]");
  EXPECT_DOUBLE_EQ(cmp["rheology"]["mu_2"].get<double>(), 0.6);
  ASSERT_TRUE(cmp.contains("calibrated"));
  const auto& cal = cmp["calibrated"];
  EXPECT_TRUE(cal["mass_flow_rate"]["continuum"]["value"].is_number());
  EXPECT_EQ(cal["mass_flow_rate"]["dem"], cmp["mass_flow_rate"]["dem"]);
  EXPECT_EQ(cal["rheology"]["target"], "discharge");
  EXPECT_EQ(cal["rheology"]["model"], "mu_of_I");
  // One point, m_f only: one free parameter, the model's first (mu_2).
  ASSERT_EQ(cal["rheology"]["parameters"].size(), 2u) << cal["rheology"].dump();
  const double mu_2 = cal["rheology"]["parameters"]["rheology.mu_2"].get<double>();
  const auto discharge = nlohmann::json::parse(read(out / "calibration" / "mu_of_I" / "discharge.json"));
  EXPECT_DOUBLE_EQ(discharge["parameters"][0]["value"].get<double>(), mu_2);
  const auto side = nlohmann::json::parse(read(out / "continuum_calibrated" / "summary.json"));
  EXPECT_DOUBLE_EQ(side["rheology"]["mu_2"].get<double>(), mu_2) << "solved with the calibrated parameters";
  for (const auto& w : cmp["warnings"]) EXPECT_EQ(w.get<std::string>().find("no reason recorded"), std::string::npos) << w;
  // The calibrated continuum is the fitted solve again, so the calibrated m_f is the calibration's.
  EXPECT_NEAR(cal["mass_flow_rate"]["continuum"]["value"].get<double>(),
              discharge["final"]["residuals"][0]["continuum"].get<double>(), 1e-3 * mu_2 + 1e-2);

  // Reanalysed, compare/summary.json keeps its calibrated part and its verdict, recomputed from the
  // sides' summaries as they are now (here each continuum's m_f changed on disk before) and with
  // the run's own label of a run (as `run --calibrated` without --target names its case run). In
  // place: the discharge calibration's file names its point by the directory it was made in.
  auto edit = [](const fs::path& f, const std::function<void(nlohmann::json&)>& change) {
    auto j = nlohmann::json::parse(read(f));
    change(j);
    std::ofstream(f) << j.dump(2);
  };
  edit(out / "continuum" / "summary.json", [](nlohmann::json& s) { s["mass_flow_rate"] = 123.0; });
  edit(out / "continuum_calibrated" / "summary.json", [](nlohmann::json& s) { s["mass_flow_rate"] = 456.0; });
  edit(out / "compare" / "summary.json", [](nlohmann::json& s) {
    for (auto& run : s["verdict"]["runs"])
      if (run["kind"] == "case") run["label"] = "the run's own label";
  });
  const auto re = siloflow("reanalyse '" + out.string() + "'", dir / "reanalyse.log");
  ASSERT_EQ(re.status, 0) << re.output;
  const auto re_cmp = nlohmann::json::parse(read(out / "compare" / "summary.json"));
  EXPECT_DOUBLE_EQ(re_cmp["mass_flow_rate"]["continuum"]["value"].get<double>(), 123.0);
  ASSERT_TRUE(re_cmp.contains("calibrated")) << "reanalyse dropped the calibrated comparison";
  EXPECT_DOUBLE_EQ(re_cmp["calibrated"]["mass_flow_rate"]["continuum"]["value"].get<double>(), 456.0);
  EXPECT_EQ(re_cmp["calibrated"]["rheology"], cal["rheology"]) << "the calibration's note is kept as it was";
  ASSERT_TRUE(re_cmp.contains("verdict")) << "reanalyse dropped the verdict";
  const auto re_dem = nlohmann::json::parse(read(out / "dem" / "summary.json"));
  std::set<std::string> kinds;
  for (const auto& run : re_cmp["verdict"]["runs"]) {
    const std::string kind = run["kind"];
    kinds.insert(kind);
    if (kind != "case" && kind != "sweep_calibrated") continue;
    const auto solved = nlohmann::json::parse(
        read(out / (kind == "case" ? "continuum" : "continuum_calibrated") / "summary.json"));
    for (const char* q : {"mass_flow_rate", "y_t_axis", "sigma_yy_at_y_t_axis"}) {
      EXPECT_EQ(run["points"][0][q]["continuum"]["value"], solved[q]) << kind << " " << q;
      EXPECT_EQ(run["points"][0][q]["dem"]["value"], re_dem[q]) << kind << " " << q;
    }
  }
  EXPECT_EQ(kinds, (std::set<std::string>{"case", "sweep_calibrated", "discharge"}));
  ASSERT_EQ(re_cmp["verdict"]["runs"].size(), 3u);
  EXPECT_TRUE(re_cmp["verdict"]["runs"][2]["points"][0]["mass_flow_rate"]["continuum"]["value"].is_number());
  EXPECT_EQ(re_cmp["verdict"]["runs"][2]["points"][0]["mass_flow_rate"]["continuum"],
            cmp["verdict"]["runs"][2]["points"][0]["mass_flow_rate"]["continuum"])
      << "the calibration's own solve, which reanalyse leaves as it was";
  EXPECT_EQ(re_cmp["verdict"]["runs"][0]["label"], "the run's own label");
  const auto& ranking = re_cmp["verdict"]["ranking"];
  EXPECT_NE(std::find(ranking.begin(), ranking.end(), "the run's own label"), ranking.end()) << ranking.dump();
  EXPECT_TRUE(re_cmp["verdict"]["calibration_consistency"].is_array());
  EXPECT_EQ(re_cmp["warnings"].dump().find(silo::kUnexplainedNull), std::string::npos) << re_cmp["warnings"].dump();

  // A case naming the calibration runs with its parameters.
  std::ofstream(dir / "from.toml") << kTinyCase << "[rheology]\nfrom = \"out/calibration/mu_of_I\"\n";
  const auto check = siloflow("check '" + (dir / "from.toml").string() + "'", dir / "check.log");
  ASSERT_EQ(check.status, 0) << check.output;
  EXPECT_NE(check.output.find("mu_2 = " + nlohmann::json(mu_2).dump()), std::string::npos) << check.output;

  // Invalid choices are exit 2 naming the option, before anything runs.
  auto bad = siloflow("run '" + (dir / "tiny.toml").string() + "' --out '" + (dir / "bad").string() + "' --target discharge",
                      dir / "bad.log");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("--target"), std::string::npos) << bad.output;
  bad = siloflow("run '" + (dir / "tiny.toml").string() + "' --out '" + (dir / "bad").string() +
                     "' --calibrated --target cells",
                 dir / "bad2.log");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "bad" / "dem"));
}

// One point (m_f alone: mu_2 free), so that the fit stays inside its bounds on this tiny silo,
// whose DEM flows at half the literature continuum's rate; two points free mu_s too, and the fit
// then runs into mu_2's bound: the sweep says why and exits 1, its points kept.
TEST(CalibratedSweep, DischargeTargetCalibratesTheSweepsPointsAndRestartsOnItsIdentity) {
  const fs::path dir = fresh("sweep");
  std::ofstream(dir / "base.toml") << kTinyCase;
  std::ofstream(dir / "one.toml") << "[sweep]\nbase = \"base.toml\"\norifice = [6]\nfill_height = [10]\n";
  const fs::path out = dir / "out";
  const std::string args = "sweep '" + (dir / "one.toml").string() + "' --out '" + out.string() +
                           "' --calibrated --target discharge --no-report";
  const auto r = siloflow(args, dir / "sweep.log");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto discharge = nlohmann::json::parse(read(out / "calibration" / "mu_of_I" / "discharge.json"));
  ASSERT_EQ(discharge["parameters"].size(), 1u);
  const auto cmp = nlohmann::json::parse(read(out / "compare" / "summary.json"));
  ASSERT_TRUE(cmp.contains("calibrated"));
  EXPECT_EQ(cmp["calibrated"]["rheology"]["target"], "discharge");
  const auto& p = discharge["parameters"][0];
  const std::string key = p["key"];
  EXPECT_DOUBLE_EQ(cmp["calibrated"]["rheology"]["parameters"][key].get<double>(), p["value"].get<double>()) << key;
  const auto s = nlohmann::json::parse(read(out / "points" / "H10_D6" / "continuum_calibrated" / "summary.json"));
  EXPECT_DOUBLE_EQ(s["rheology"][key.substr(9)].get<double>(), p["value"].get<double>()) << key;
  EXPECT_EQ(s["rheology"]["calibration"]["target"], "discharge");
  // Restart: the same calibration (every solve cached), so the calibrated point is not solved again.
  const auto again = siloflow(args, dir / "again.log");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find(" 0 solves made"), std::string::npos) << again.output;
  EXPECT_EQ(again.output.find("calibrated continuum started"), std::string::npos) << again.output;

  std::ofstream(dir / "two.toml") << "[sweep]\nbase = \"base.toml\"\norifice = [5, 7]\nfill_height = [10]\n";
  const auto two = siloflow("sweep '" + (dir / "two.toml").string() + "' --out '" + (dir / "two").string() +
                                "' --calibrated --target discharge --no-report -j 2",
                            dir / "two.log");
  EXPECT_EQ(two.status, 1) << two.output;
  EXPECT_NE(two.output.find("the calibration cannot fit: rheology.mu_2"), std::string::npos) << two.output;
  EXPECT_TRUE(fs::exists(dir / "two" / "points" / "H10_D5" / "continuum" / "summary.json"));
  EXPECT_TRUE(fs::exists(dir / "two" / "calibration" / "mu_of_I" / "discharge.json"));
}
