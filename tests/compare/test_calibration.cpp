// mu(I) calibration (compare/calibration/calibration.hpp) on a synthetic fields.h5, written with
// write_fields_h5, whose cells follow a known mu(I) law with Gaussian noise of known size (given
// as the sigma_xy stderr field): the calibration recovers mu_s, mu_2 and I0 within 3 of its
// standard errors, leaves out the dilute and wall cells (which carry junk), and writes a
// rheology.toml that a case file accepts as its [rheology] block, plus calibration.json.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "compare/calibration/calibration.hpp"
#include "compare/case/case_file.hpp"
#include "compare/fields/derived_fields.hpp"
#include "compare/fields/field_io.hpp"
#include "synthetic_mu_of_I.hpp"

namespace silo {
namespace {

namespace fs = std::filesystem;
using namespace synthetic;

TEST(Calibration, RecoversAKnownMuOfILawWithinErrors) {
  const CalibrationResult r = calibrate_mu_of_I(synthetic_fields(), "synthetic");
  const MuOfIFit& f = r.fit;
  EXPECT_TRUE(f.status.converged) << f.status.message;
  EXPECT_TRUE(f.status.weighted);
  EXPECT_EQ(r.cells_total, 2000u);
  // Interior columns 1..38, rows 1..44; the cells with I > 1 (small P, large |x|) are cut too.
  EXPECT_LE(r.cells_used, 38u * 44u);
  EXPECT_GT(r.cells_used, 1000u);
  EXPECT_NEAR(f.mu_s.value, kMuS, 3 * f.mu_s.error);
  EXPECT_NEAR(f.mu_2.value, kMu2, 3 * f.mu_2.error);
  EXPECT_NEAR(f.I0.value, kI0, 3 * f.I0.error);
  EXPECT_LT(f.I0.error, 0.05);
  EXPECT_GE(f.I_min, 1e-4);
  EXPECT_LE(f.I_max, 1.0);
  // Errors at face value: chi2 per degree of freedom near 1.
  EXPECT_NEAR(f.status.chi2 / static_cast<double>(f.status.dof), 1.0, 0.15);
}

TEST(Calibration, WritesRheologyTomlAndCalibrationJson) {
  const fs::path dir = fs::temp_directory_path() / "siloflow_calibration_test";
  fs::remove_all(dir);
  write_fields_h5(dir / "dem" / "fields.h5", synthetic_fields(), {{"source", "synthetic"}});
  const CalibrationResult r = calibrate_result_dir(dir);
  std::ifstream toml_in(dir / "calibration" / "rheology.toml");
  std::stringstream toml;
  toml << toml_in.rdbuf();
  const Case c = parse_case(toml.str(), "rheology.toml");  // a valid [rheology] block
  EXPECT_NEAR(c.rheology.mu_s, r.fit.mu_s.value, 1e-5 * std::fabs(r.fit.mu_s.value));
  EXPECT_NEAR(c.rheology.mu_2, r.fit.mu_2.value, 1e-5 * std::fabs(r.fit.mu_2.value));
  EXPECT_NEAR(c.rheology.I0, r.fit.I0.value, 1e-5 * r.fit.I0.value);
  EXPECT_NE(toml.str().find("+-"), std::string::npos);
  std::ifstream json_in(dir / "calibration" / "calibration.json");
  const auto j = nlohmann::json::parse(json_in);
  for (const char* k : {"mu_s", "mu_2", "I0"}) {
    EXPECT_TRUE(j[k]["value"].is_number()) << k;
    EXPECT_TRUE(j[k]["stderr"].is_number()) << k;
  }
  EXPECT_EQ(j["cells_used"].get<std::size_t>(), r.cells_used);
  EXPECT_EQ(j["I_range"].size(), 2u);
  EXPECT_TRUE(j["chi2"].is_number());
  EXPECT_TRUE(j.contains("selection"));
  for (const auto& e : fs::directory_iterator(dir / "calibration"))
    EXPECT_EQ(e.path().extension() == ".tmp", false) << e.path();  // atomic: no temporaries left
}

// Pooling (the sweep's calibration): two files of the same law with independent noise give the
// concatenated cells, recover the law within the pooled errors, and shrink the errors by about
// sqrt(2) (twice the cells at the same noise); a missing file is an input error naming it.
TEST(Calibration, PoolsSeveralFieldsFiles) {
  const CalibrationResult one = calibrate_mu_of_I(synthetic_fields(7), "a");
  const FieldSet a = synthetic_fields(7), b = synthetic_fields(11);
  const CalibrationResult both = calibrate_mu_of_I({{&a, "a"}, {&b, "b"}});
  EXPECT_EQ(both.cells_total, 2 * one.cells_total);
  EXPECT_EQ(both.cells_used, 2 * one.cells_used);
  EXPECT_EQ(both.source, "a, b");
  const MuOfIFit& f = both.fit;
  EXPECT_TRUE(f.status.converged) << f.status.message;
  EXPECT_NEAR(f.mu_s.value, kMuS, 3 * f.mu_s.error);
  EXPECT_NEAR(f.mu_2.value, kMu2, 3 * f.mu_2.error);
  EXPECT_NEAR(f.I0.value, kI0, 3 * f.I0.error);
  // sqrt(2) from the doubled cell count; 10 % for the different noise draws.
  EXPECT_NEAR(one.fit.I0.error / f.I0.error, std::sqrt(2.0), 0.1 * std::sqrt(2.0));

  const fs::path dir = fs::temp_directory_path() / "siloflow_calibration_pool_test";
  fs::remove_all(dir);
  write_fields_h5(dir / "p1" / "dem" / "fields.h5", a, {{"source", "synthetic"}});
  write_fields_h5(dir / "p2" / "dem" / "fields.h5", b, {{"source", "synthetic"}});
  const CalibrationResult written = calibrate_result_dirs({dir / "p1", dir / "p2"}, dir);
  EXPECT_EQ(written.cells_used, both.cells_used);
  EXPECT_TRUE(fs::exists(dir / "calibration" / "rheology.toml"));
  EXPECT_TRUE(fs::exists(dir / "calibration" / "calibration.json"));
  // cells.csv: one line per used cell after the header, the second file's cells last.
  std::ifstream csv(dir / "calibration" / "cells.csv");
  std::string line, last;
  std::size_t lines = 0;
  while (std::getline(csv, line)) {
    ++lines;
    last = line;
  }
  EXPECT_EQ(lines, 1 + written.cells_used);
  EXPECT_EQ(last.substr(last.rfind(',') + 1), "1");
  EXPECT_THROW((void)calibrate_result_dirs({dir / "p1", dir / "missing"}, dir), CaseError);
}

TEST(Calibration, TooFewCellsIsAnError) {
  FieldSet fs = synthetic_fields();
  for (double& v : fs.fields["phi"].value) v = 0.1;  // everything dilute
  EXPECT_THROW((void)calibrate_mu_of_I(fs, "synthetic"), std::runtime_error);
}

}  // namespace
}  // namespace silo
