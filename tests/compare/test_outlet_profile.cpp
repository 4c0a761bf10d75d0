// The outlet profiles (compare/fields/outlet_profile.hpp): on a hand-made field set the profile
// takes the outlet row's cells over the orifice, the integrals and the decomposition of the flux
// ratio are the hand-computed ones, the density and velocity factors multiply to the flux ratio,
// the flux density's errors are the replicas' spread, nulls get reasons, and /profiles/outlet
// reads back from a fields file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "compare/fields/field_io.hpp"
#include "compare/fields/outlet_profile.hpp"
#include "compare/side_by_side.hpp"

namespace silo {
namespace {

// 8 x 4 cells of 1 d over x in [-4, 4], y in [-1, 3]: the outlet row is j = 1 (y in [0, 1]), the
// orifice D = 4 covers the columns centred on -1.5, -0.5, 0.5, 1.5. Every other cell holds a
// value that would show if the wrong row or column were taken.
FieldSet fields(const std::vector<double>& vy_row, const std::vector<double>* phi_row) {
  FieldSet fs;
  fs.grid = {8, 4, -4.0, -1.0, 1.0, 1.0};
  std::vector<double> vy(fs.grid.size(), -100.0), phi(fs.grid.size(), 0.01), se(fs.grid.size(), 9.0);
  for (std::size_t k = 0; k < 4; ++k) {
    vy[fs.grid.index(2 + k, 1)] = vy_row[k];
    if (phi_row != nullptr) {
      phi[fs.grid.index(2 + k, 1)] = (*phi_row)[k];
      se[fs.grid.index(2 + k, 1)] = 0.01 * static_cast<double>(k + 1);
    }
  }
  fs.fields["vy"] = Field{"sqrt(g d)", "", vy, {}};
  if (phi_row != nullptr) fs.fields["phi"] = Field{"1", "", phi, se};
  return fs;
}

const std::vector<double> kDemPhi{0.6, 0.8, 0.8, 0.6};
const std::vector<double> kDemVy{-1.0, -2.0, -2.0, -1.0};
const std::vector<double> kContVy{-1.5, -2.5, -2.5, -1.5};

TEST(OutletProfile, TakesTheOutletRowOverTheOrifice) {
  const OutletProfile p = outlet_profile(fields(kDemVy, &kDemPhi), 4.0);
  ASSERT_EQ(p.x.size(), 4u);
  EXPECT_DOUBLE_EQ(p.x.front(), -1.5);
  EXPECT_DOUBLE_EQ(p.x.back(), 1.5);
  EXPECT_DOUBLE_EQ(p.y, 0.5);
  EXPECT_EQ(p.phi, kDemPhi);
  EXPECT_EQ(p.v_y, kDemVy);
  EXPECT_DOUBLE_EQ(p.flux_density[1], -1.6);
  EXPECT_DOUBLE_EQ(p.phi_stderr[2], 0.03);
  EXPECT_TRUE(std::isnan(p.v_y_stderr[0]));          // vy has no stderr
  EXPECT_TRUE(std::isnan(p.flux_density_stderr[0]));  // until the replicas give it
}

TEST(OutletProfile, IntegralsAndDecompositionAreTheHandComputedOnes) {
  const OutletProfile d = outlet_profile(fields(kDemVy, &kDemPhi), 4.0);
  // The continuum without a phi field: its uniform bulk density.
  const OutletProfile c = outlet_profile(fields(kContVy, nullptr), 4.0, 0.84, "uniform");
  EXPECT_EQ(c.phi, std::vector<double>(4, 0.84));
  const OutletIntegrals qd = outlet_integrals(d), qc = outlet_integrals(c);
  // DEM: Q = -(0.6 + 1.6 + 1.6 + 0.6) = -4.4, V = -6, phi_Q = 4.4 / 6, mean v_y = -6 / 4.
  EXPECT_NEAR(qd.flux, -4.4, 1e-14);
  EXPECT_NEAR(qd.velocity_integral, -6.0, 1e-14);
  EXPECT_NEAR(qd.phi_flux_weighted, 4.4 / 6.0, 1e-14);
  EXPECT_NEAR(qd.v_y_mean, -1.5, 1e-14);
  EXPECT_EQ(qd.columns, 4u);
  EXPECT_DOUBLE_EQ(qd.width, 4.0);
  // Continuum: V = -8, Q = -6.72, phi_Q = 0.84.
  EXPECT_NEAR(qc.flux, -6.72, 1e-14);
  EXPECT_NEAR(qc.phi_flux_weighted, 0.84, 1e-14);
  EXPECT_NEAR(qc.v_y_mean, -2.0, 1e-14);

  const OutletErrors ed{0.22, 0.3, 0.011, 0.075};  // 5 % on Q, V and mean v_y; 1.5 % on phi_Q
  const nlohmann::json dem = {{"outlet", outlet_summary(d, qd, &ed)}};
  const nlohmann::json cont = {{"outlet", outlet_summary(c, qc, nullptr)}};
  EXPECT_FALSE(cont["outlet"].contains("flux_stderr"));
  const nlohmann::json o = compare_outlets(dem, cont);
  EXPECT_NEAR(o["flux"]["ratio"].get<double>(), 6.72 / 4.4, 1e-14);
  EXPECT_DOUBLE_EQ(o["flux"]["dem"]["stderr"].get<double>(), 0.22);
  EXPECT_TRUE(o["flux"]["continuum"]["stderr"].is_null());
  const auto& dec = o["decomposition"];
  const double ratio = dec["flux_ratio"]["value"].get<double>();
  const double rho = dec["density_factor"]["value"].get<double>();
  const double vel = dec["velocity_factor"]["value"].get<double>();
  EXPECT_NEAR(ratio, 6.72 / 4.4, 1e-14);
  EXPECT_NEAR(rho, 0.84 / (4.4 / 6.0), 1e-14);  // 1.145...
  EXPECT_NEAR(vel, 8.0 / 6.0, 1e-14);
  EXPECT_NEAR(rho * vel, ratio, 1e-15 * ratio);  // the two factors make the flux ratio
  EXPECT_LT(std::fabs(dec["product_minus_flux_ratio"].get<double>()), 1e-14);
  EXPECT_NEAR(dec["flux_ratio"]["stderr"].get<double>(), 0.05 * ratio, 1e-14);  // the DEM's relative error
  EXPECT_NEAR(dec["density_factor"]["stderr"].get<double>(), 0.015 * rho, 1e-14);

  // The whole comparison carries it, every null explained.
  const nlohmann::json cmp = compare_summaries(dem, cont);
  EXPECT_EQ(cmp["outlet"]["decomposition"]["flux_ratio"], dec["flux_ratio"]);
  EXPECT_EQ(cmp["warnings"].dump().find(kUnexplainedNull), std::string::npos) << cmp["warnings"].dump();
}

TEST(OutletProfile, FluxDensityErrorsAreTheReplicasSpread) {
  OutletProfile p = outlet_profile(fields(kDemVy, &kDemPhi), 4.0);
  const OutletProfile a = outlet_profile(fields({-1.0, -2.0, -2.0, -1.0}, &kDemPhi), 4.0);
  const OutletProfile b = outlet_profile(fields({-1.2, -2.0, -2.5, -1.0}, &kDemPhi), 4.0);
  attach_flux_density_errors(p, {a, b});
  // Two replicas: stderr of the mean = |f_a - f_b| / 2.
  EXPECT_NEAR(p.flux_density_stderr[0], 0.6 * 0.2 / 2, 1e-14);
  EXPECT_NEAR(p.flux_density_stderr[1], 0.0, 1e-14);
  EXPECT_NEAR(p.flux_density_stderr[2], 0.8 * 0.5 / 2, 1e-14);
  attach_flux_density_errors(p, {a});
  EXPECT_TRUE(std::isnan(p.flux_density_stderr[0]));  // one replica: no spread
}

TEST(OutletProfile, UndefinedIntegralsGetReasons) {
  std::vector<double> vy = kDemVy;
  vy[2] = std::nan("");
  const OutletProfile gap = outlet_profile(fields(vy, &kDemPhi), 4.0);
  const OutletIntegrals q = outlet_integrals(gap);
  EXPECT_TRUE(std::isnan(q.flux));
  auto r = outlet_null_reasons(gap, q);
  ASSERT_EQ(r.size(), 4u);
  EXPECT_NE(r[0].reason.find("no v_y at x = 0.5"), std::string::npos) << r[0].reason;

  const OutletProfile closed = outlet_profile(fields(kDemVy, &kDemPhi), 0.0);
  EXPECT_TRUE(closed.x.empty());
  EXPECT_TRUE(std::isnan(outlet_integrals(closed).flux));
  r = outlet_null_reasons(closed, outlet_integrals(closed));
  ASSERT_FALSE(r.empty());
  EXPECT_NE(r[0].reason.find("closed"), std::string::npos);

  // A summary from before the outlet profiles: the comparison's outlet is null, and says why.
  const nlohmann::json cmp = compare_summaries({{"mass_flow_rate", 10.0}}, {{"mass_flow_rate", 11.0}});
  EXPECT_TRUE(cmp["outlet"]["decomposition"]["flux_ratio"]["value"].is_null());
  EXPECT_NE(cmp["warnings"].dump().find("has no \\\"outlet\\\" object"), std::string::npos) << cmp["warnings"].dump();
  EXPECT_EQ(cmp["warnings"].dump().find(kUnexplainedNull), std::string::npos) << cmp["warnings"].dump();
}

TEST(OutletProfile, TableReadsBackFromAFieldsFile) {
  const OutletProfile p = outlet_profile(fields(kDemVy, &kDemPhi), 4.0);
  const auto file = std::filesystem::temp_directory_path() /
                    ("siloflow_outlet_test_" + std::to_string(getpid()) + ".h5");
  write_fields_h5(file, fields(kDemVy, &kDemPhi), {{"source", "synthetic"}}, {outlet_table(p, true)});
  std::vector<NamedTable> tables;
  (void)read_fields_h5(file, nullptr, &tables);
  ASSERT_EQ(tables.size(), 1u);
  const NamedTable& t = tables[0];
  EXPECT_EQ(t.name, "outlet");
  const std::vector<std::string> names{"x", "phi", "phi_stderr", "v_y", "v_y_stderr", "flux_density",
                                       "flux_density_stderr"};
  EXPECT_EQ(t.column_names, names);
  EXPECT_EQ(t.units[5], "rho sqrt(g d)");
  EXPECT_EQ(t.columns[5], p.flux_density);
  EXPECT_EQ(outlet_table(p, false).column_names.size(), 4u);  // the continuum's: no stderr columns
  std::filesystem::remove(file);
  std::filesystem::remove(xdmf_path_for(file));
}

}  // namespace
}  // namespace silo
