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

namespace silo {
namespace {

namespace fs = std::filesystem;

constexpr double kMuS = 0.35, kMu2 = 0.65, kI0 = 0.3, kNoise = 0.005;

Field field(const FieldGrid& g, double v = 0) { return Field{"", "", std::vector<double>(g.size(), v), {}}; }

// W = 40, H = 50, cells of 1 d. v_y = -c x^2 / 2 gives gammadot = c |x| exactly (central
// differences are exact for quadratics); P = 1 + 0.8 (H - y); sigma_xx = sigma_yy = P, so
// |dev sigma| = |sigma_xy| and sigma_xy = mu P with mu = mu(I) + noise. The top five rows are
// dilute (phi = 0.1) and the wall columns carry mu = 5: both must be left out.
FieldSet synthetic_fields() {
  FieldSet fs;
  fs.grid = FieldGrid{40, 50, -20, 0, 1, 1};
  const FieldGrid& g = fs.grid;
  const double c = 0.1;
  fs.fields["vx"] = field(g);
  fs.fields["vy"] = field(g);
  fs.fields["sigma_xx"] = field(g);
  fs.fields["sigma_yy"] = field(g);
  fs.fields["sigma_xy"] = field(g);
  fs.fields["phi"] = field(g, 0.8);
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      const double x = g.x_centre(i), y = g.y_centre(j), P = 1 + 0.8 * (50 - y);
      fs.fields["vy"].value[k] = -0.5 * c * x * x;
      fs.fields["sigma_xx"].value[k] = P;
      fs.fields["sigma_yy"].value[k] = P;
      if (j >= 45) fs.fields["phi"].value[k] = 0.1;
    }
  FieldSet derived = fs;
  add_derived_fields(derived);
  const auto& I = derived.at("inertial_number").value;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, kNoise);
  Field& sxy = fs.fields["sigma_xy"];
  sxy.stderr_value.assign(g.size(), 0);
  fs.fields["sigma_xx"].stderr_value.assign(g.size(), 0);
  fs.fields["sigma_yy"].stderr_value.assign(g.size(), 0);
  for (std::size_t j = 0; j < g.ny; ++j)
    for (std::size_t i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      const double P = fs.fields["sigma_yy"].value[k];
      const bool junk = i == 0 || i + 1 == g.nx || j == 0 || j >= 45;
      const double mu = junk ? 5.0 : mu_of_I(I[k], kMuS, kMu2, kI0) + noise(rng);
      sxy.value[k] = mu * P;
      sxy.stderr_value[k] = kNoise * P;  // stderr(mu) = stderr(sigma_xy) / P here
    }
  return fs;
}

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

TEST(Calibration, TooFewCellsIsAnError) {
  FieldSet fs = synthetic_fields();
  for (double& v : fs.fields["phi"].value) v = 0.1;  // everything dilute
  EXPECT_THROW((void)calibrate_mu_of_I(fs, "synthetic"), std::runtime_error);
}

}  // namespace
}  // namespace silo
