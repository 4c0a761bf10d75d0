// The rheology models behind continuum/rheology_model.hpp, pointwise: the default model is the
// existing mu(I) bit for bit, the dilatancy law and its derivative, the nonlocal fluidity law, the
// well-posedness checks, and bad keys exiting with 2 through `siloflow check`.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "compare/case/case_file.hpp"
#include "continuum/rheology.hpp"
#include "continuum/rheology_curves.hpp"
#include "continuum/rheology_model.hpp"

namespace sc = silo::continuum;

namespace {

silo::Case case_with(const std::vector<std::string>& overrides) {
  return silo::parse_case("", "models.toml", overrides);
}

std::unique_ptr<sc::RheologyModel> model(const std::vector<std::string>& overrides, double rho_b = 0.84) {
  return sc::make_rheology_model(case_with(overrides), rho_b);
}

// The key of the CaseError that make_rheology_model throws, or "" when the case is accepted.
std::string error_key(const silo::Case& c) {
  try {
    (void)sc::make_rheology_model(c, 0.84);
  } catch (const silo::CaseError& e) {
    EXPECT_NE(std::string(e.what()).find(e.key()), std::string::npos) << e.what();
    return e.key();
  }
  return "";
}

}  // namespace

TEST(RheologyModel, DefaultIsMuOfIAndIdenticalToEtaEff) {
  for (const char* reg : {"clamp", "barker_gray"}) {
    const silo::Case c = case_with({std::string("rheology.regularisation=\"") + reg + "\""});
    const auto m = sc::make_rheology_model(c, 0.84);
    ASSERT_EQ(m->name(), "mu_of_I");
    EXPECT_FALSE(m->compressible());
    EXPECT_FALSE(m->nonlocal());
    EXPECT_EQ(m->fluidity_law(), nullptr);
    const sc::Rheology r = sc::make_rheology(c.rheology);
    const double nan = std::nan("");
    for (double p : {-1.0, 0.0, 1e-5, 1e-3, 0.3, 2.0, 40.0})
      for (double gd : {0.0, 1e-9, 1e-4, 1e-2, 0.3, 1.0, 30.0}) {
        // Bit for bit: the model calls the same function.
        EXPECT_EQ(m->viscosity(gd, p, nan), sc::eta_eff(r, gd, p)) << reg << " p " << p << " gd " << gd;
        EXPECT_EQ(m->inertial_number(gd, p), sc::inertial_number(r, gd, p));
      }
    for (double I : {0.0, 1e-6, 1e-3, 0.0115, 0.1, 1.0, 10.0}) EXPECT_EQ(m->friction(I), sc::mu_of_I(r, I));
    EXPECT_EQ(m->packing_fraction(0.5), 0.84);
    EXPECT_EQ(m->packing_fraction_derivative(0.5), 0.0);
    EXPECT_EQ(m->bulk_viscosity(0.1, 1.0), 0.0);
  }
}

TEST(RheologyModel, BarkerWindowOfTheLiteratureMuOfI) {
  // Barker et al. 2015: (0.32, 0.60, 0.40) is well posed only for about 1.4e-2 < I < 1.8
  // (shared/reference/continuum.md). Locate both sign changes on a fine log grid.
  const silo::Case c = case_with({});
  const sc::Rheology r = sc::make_rheology(c.rheology);
  auto lhs = [&](double I) {
    const double dmu = (r.mu_2 - r.mu_s) * r.I0 / ((r.I0 + I) * (r.I0 + I));
    return sc::barker_ill_posedness(sc::mu_jop(r, I), I * dmu);
  };
  std::vector<double> roots;
  double prev = lhs(1e-6);
  for (double I = 1e-6 * 1.001; I < 1e3; I *= 1.001) {
    const double v = lhs(I);
    if ((v > 0) != (prev > 0)) roots.push_back(I);
    prev = v;
  }
  ASSERT_EQ(roots.size(), 2u);
  EXPECT_NEAR(roots[0], 0.0137, 0.0005);
  EXPECT_NEAR(roots[1], 1.816, 0.01);
  EXPECT_GT(lhs(1e-3), 0);  // ill posed at low I
  EXPECT_LT(lhs(0.3), 0);   // well posed in between
  EXPECT_GT(lhs(10.0), 0);  // ill posed at high I
}

TEST(RheologyModel, DilatancyLawValuesLimitsAndSlope) {
  const auto m = model({"rheology.model=\"mu_of_I_phi_of_I\""});
  ASSERT_EQ(m->name(), "mu_of_I_phi_of_I");
  EXPECT_TRUE(m->compressible());
  // Defaults phi_max 0.84, phi_min 0.60, I_phi 0.8: Phi(I_phi) is halfway.
  EXPECT_DOUBLE_EQ(m->packing_fraction(0.0), 0.84);
  EXPECT_NEAR(m->packing_fraction(0.8), 0.72, 1e-14);
  EXPECT_NEAR(m->packing_fraction(1e12), 0.60, 1e-12);
  EXPECT_DOUBLE_EQ(m->packing_fraction(std::numeric_limits<double>::infinity()), 0.60);
  // Small-I slope a = (phi_max - phi_min) / I_phi = 0.3 (da Cruz et al. 2005's linear law).
  EXPECT_NEAR(m->packing_fraction_derivative(0.0), -0.3, 1e-14);
  double prev = 1.0;
  for (double I = 1e-6; I < 1e3; I *= 1.3) {
    const double phi = m->packing_fraction(I);
    EXPECT_LT(phi, prev);
    EXPECT_GT(phi, 0.60);
    prev = phi;
    // Analytic derivative against a central difference with dI = 1e-4 (I + I_phi): truncation
    // ~ (dI / (I + I_phi))^2 = 1e-8 relative, round-off ~ 1e-16 / dI < 1e-11.
    // Checked where I - dI > 0 (the law is continued by phi_max below I = 0).
    if (I < 1e-3) continue;
    const double dI = 1e-4 * (I + 0.8);
    const double fd = (m->packing_fraction(I + dI) - m->packing_fraction(I - dI)) / (2 * dI);
    EXPECT_NEAR(m->packing_fraction_derivative(I), fd, 1e-6 * std::abs(fd) + 1e-12) << I;
  }
  // Shear law: the mu(I) of the local model; the bulk viscosity mu_b p / gammadot (mu_b = 1.5).
  const auto local = model({});
  for (double gd : {1e-3, 0.1, 2.0}) EXPECT_EQ(m->viscosity(gd, 3.0, std::nan("")), local->viscosity(gd, 3.0, std::nan("")));
  EXPECT_NEAR(m->bulk_viscosity(0.5, 2.0), 1.5 * 2.0 / 0.5, 1e-14);
  EXPECT_DOUBLE_EQ(m->bulk_viscosity(0.0, 2.0), 1e4);  // at rest: the eta_max cap
  EXPECT_DOUBLE_EQ(m->bulk_viscosity(0.5, 0.0), 0.0);  // unconfined
}

// mu_of_I_dilatancy: the critical state is mu_of_I_phi_of_I's Phi(I); the shear law mu_of_I's; no
// bulk viscosity; K the rate of its dilatancy law.
TEST(RheologyModel, DilatancyRateModelSharesPhiAndMuAndCarriesK) {
  const auto m = model({"rheology.model=\"mu_of_I_dilatancy\"", "rheology.dilatancy_K=3.5"});
  ASSERT_EQ(m->name(), "mu_of_I_dilatancy");
  EXPECT_TRUE(m->compressible());
  EXPECT_DOUBLE_EQ(m->dilatancy_rate(), 3.5);
  const auto enslaved = model({"rheology.model=\"mu_of_I_phi_of_I\""});
  EXPECT_DOUBLE_EQ(enslaved->dilatancy_rate(), 0.0);
  const auto local = model({});
  for (double I : {0.0, 1e-3, 0.3, 0.8, 5.0}) {
    EXPECT_EQ(m->packing_fraction(I), enslaved->packing_fraction(I)) << I;
    EXPECT_EQ(m->packing_fraction_derivative(I), enslaved->packing_fraction_derivative(I)) << I;
  }
  for (double gd : {1e-3, 0.1, 2.0}) {
    EXPECT_EQ(m->viscosity(gd, 3.0, std::nan("")), local->viscosity(gd, 3.0, std::nan("")));
    EXPECT_EQ(m->bulk_viscosity(gd, 3.0), 0.0);
  }
  EXPECT_EQ(m->parameters().at("dilatancy_K").get<double>(), 3.5);
}

TEST(RheologyModel, NonlocalFluidityLaw) {
  const auto m = model({"rheology.model=\"nonlocal\""});
  ASSERT_TRUE(m->nonlocal());
  const sc::FluidityLaw* law = m->fluidity_law();
  ASSERT_NE(law, nullptr);
  EXPECT_EQ(law->boundary(), sc::FluidityBoundary::neumann);
  // b defaults to (mu_2 - mu_s) / I0 = 0.7: g_loc = sqrt(p) (mu - mu_s) / (b mu).
  EXPECT_NEAR(law->local_fluidity(0.46, 4.0), 2.0 * 0.14 / (0.7 * 0.46), 1e-14);
  EXPECT_EQ(law->local_fluidity(0.32, 4.0), 0.0);
  EXPECT_EQ(law->local_fluidity(0.2, 4.0), 0.0);
  EXPECT_EQ(law->local_fluidity(0.5, 0.0), 0.0);
  // The homogeneous limit: gammadot = g_loc mu is the local law's I sqrt(p) with I = (mu - mu_s) / b.
  const double mu = 0.4, p = 2.5;
  const double gd = law->local_fluidity(mu, p) * mu;
  EXPECT_NEAR(m->friction(m->inertial_number(gd, p)), mu, 1e-14);
  // xi = A / sqrt(|mu - mu_s|), A = 0.48, capped at xi_max = 10 near mu_s.
  EXPECT_NEAR(law->cooperativity_length(0.36), 0.48 / 0.2, 1e-14);
  EXPECT_NEAR(law->cooperativity_length(0.28), 0.48 / 0.2, 1e-14);
  EXPECT_DOUBLE_EQ(law->cooperativity_length(0.32), 10.0);
  EXPECT_DOUBLE_EQ(law->cooperativity_length(0.3201), 10.0);
  // eta = p / g between the clamps.
  EXPECT_NEAR(m->viscosity(0.0, 3.0, 0.5), 6.0, 1e-14);
  EXPECT_DOUBLE_EQ(m->viscosity(0.0, 3.0, 0.0), 1e4);
  EXPECT_DOUBLE_EQ(m->viscosity(0.0, 3.0, 1e3), 1.0);
  EXPECT_DOUBLE_EQ(m->viscosity(0.0, -1.0, 0.5), 1.0);
  EXPECT_THROW((void)m->viscosity(0.0, 3.0, std::nan("")), std::invalid_argument);
  const auto b = model({"rheology.model=\"nonlocal\"", "rheology.nonlocal_b=0.9377",
                        "rheology.fluidity_boundary=\"local\""});
  EXPECT_NEAR(b->fluidity_law()->local_fluidity(0.46, 1.0), 0.14 / (0.9377 * 0.46), 1e-14);
  EXPECT_EQ(b->fluidity_law()->boundary(), sc::FluidityBoundary::local);
}

TEST(RheologyModel, BadParametersNameTheKey) {
  silo::Case c = case_with({});
  EXPECT_EQ(error_key(c), "");
  c.rheology.model = "granular_soup";  // past the schema (a Case built in code)
  EXPECT_EQ(error_key(c), "rheology.model");
  const std::string phi = "rheology.model=\"mu_of_I_phi_of_I\"";
  EXPECT_EQ(error_key(case_with({phi})), "");
  EXPECT_EQ(error_key(case_with({phi, "rheology.phi_min=0.84"})), "rheology.phi_min");
  EXPECT_EQ(error_key(case_with({phi, "rheology.phi_min=0.9"})), "rheology.phi_min");
  // Heyman et al. 2017 in 2D: mu_b > 2 (1 - mu_s) = 1.36 with mu_s = 0.32, > 2 with Barker-Gray.
  EXPECT_EQ(error_key(case_with({phi, "rheology.bulk_friction=1.3"})), "rheology.bulk_friction");
  EXPECT_EQ(error_key(case_with({phi, "rheology.bulk_friction=1.37"})), "");
  EXPECT_EQ(error_key(case_with({phi, "rheology.regularisation=\"barker_gray\""})), "rheology.bulk_friction");
  EXPECT_EQ(error_key(case_with({phi, "rheology.regularisation=\"barker_gray\"", "rheology.bulk_friction=2.1"})), "");
  const std::string dil = "rheology.model=\"mu_of_I_dilatancy\"";
  EXPECT_EQ(error_key(case_with({dil})), "");
  EXPECT_EQ(error_key(case_with({dil, "rheology.phi_min=0.84"})), "rheology.phi_min");
  silo::Case dk = case_with({dil});
  dk.rheology.dilatancy_K = 0;  // past the schema's range (a Case built in code)
  EXPECT_EQ(error_key(dk), "rheology.dilatancy_K");
  dk.rheology.dilatancy_K = std::numeric_limits<double>::infinity();
  EXPECT_EQ(error_key(dk), "rheology.dilatancy_K");
  const std::string nl = "rheology.model=\"nonlocal\"";
  EXPECT_EQ(error_key(case_with({nl})), "");
  EXPECT_EQ(error_key(case_with({nl, "rheology.regularisation=\"barker_gray\""})), "rheology.regularisation");
  silo::Case bc = case_with({nl});
  bc.rheology.fluidity_boundary = "dirichlet";
  EXPECT_EQ(error_key(bc), "rheology.fluidity_boundary");
  bc = case_with({nl});
  bc.rheology.nonlocal_A = 0;
  EXPECT_EQ(error_key(bc), "rheology.nonlocal_A");
}

namespace {

// Runs `siloflow check models.toml --set ...`; returns the exit code and stderr.
std::pair<int, std::string> check_with(const std::string& sets) {
  const auto dir = std::filesystem::temp_directory_path() / "siloflow_rheology_model_test";
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "models.toml") << "[silo]\norifice = 14\n"; }
  const std::string exe = std::string(SILOFLOW_BINARY_DIR) + "/bin/siloflow";
  const std::string cmd = exe + " check " + (dir / "models.toml").string() + " " + sets + " > /dev/null 2> " +
                          (dir / "err.txt").string();
  const int status = std::system(cmd.c_str());
  std::ifstream in(dir / "err.txt");
  std::ostringstream err;
  err << in.rdbuf();
  std::filesystem::remove_all(dir);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, err.str()};
}

}  // namespace

TEST(RheologyModel, CommandLineExitsWithTwoNamingTheKey) {
  struct Bad {
    std::string sets, key;
  };
  const std::vector<Bad> bad = {
      {"--set rheology.model=granular_soup", "rheology.model"},
      {"--set rheology.model=mu_of_I_phi_of_I --set rheology.phi_min=0.9", "rheology.phi_min"},
      {"--set rheology.model=mu_of_I_phi_of_I --set rheology.bulk_friction=0.5", "rheology.bulk_friction"},
      {"--set rheology.model=mu_of_I_phi_of_I --set rheology.I_phi=0", "rheology.I_phi"},
      {"--set rheology.model=mu_of_I_dilatancy --set rheology.dilatancy_K=0", "rheology.dilatancy_K"},
      {"--set rheology.model=mu_of_I_dilatancy --set rheology.phi_max=0.5", "rheology.phi_min"},
      {"--set rheology.model=nonlocal --set rheology.nonlocal_A=-1", "rheology.nonlocal_A"},
      {"--set rheology.model=nonlocal --set rheology.nonlocal_xi_max=0", "rheology.nonlocal_xi_max"},
      {"--set rheology.model=nonlocal --set rheology.fluidity_boundary=dirichlet", "rheology.fluidity_boundary"},
      {"--set rheology.model=nonlocal --set rheology.regularisation=barker_gray", "rheology.regularisation"},
  };
  for (const auto& b : bad) {
    const auto [code, err] = check_with(b.sets);
    EXPECT_EQ(code, 2) << b.sets << "\n" << err;
    EXPECT_NE(err.find(b.key), std::string::npos) << b.sets << "\n" << err;
  }
  for (const char* good : {"--set rheology.model=mu_of_I_phi_of_I", "--set rheology.model=mu_of_I_dilatancy",
                           "--set rheology.model=nonlocal"}) {
    const auto [code, err] = check_with(good);
    EXPECT_EQ(code, 0) << good << "\n" << err;
  }
}

// The verdict's model curves (continuum/rheology_curves.hpp): each model's own mu(I) and Phi(I)
// at hand-computable points, with a run's free and fixed keys applied to the point's case.
TEST(RheologyCurves, VerdictRunCurvesAtHandComputedPoints) {
  const auto I = sc::curve_inertial_numbers();
  ASSERT_EQ(I.size(), 51u);
  EXPECT_DOUBLE_EQ(I.front(), 1e-4);
  EXPECT_NEAR(I[30], 0.1, 1e-15);
  EXPECT_NEAR(I[40], 1.0, 1e-15);
  EXPECT_NEAR(I.back(), 10.0, 1e-13);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "siloflow_rheology_curves_test";
  std::filesystem::create_directories(dir);
  const auto case_file = dir / "case.toml";
  std::ofstream(case_file) << "[silo]\nwidth = 40.0\nfill_height = 250.0\norifice = 9\n";
  // A discharge calibration: mu_2 and mu_s free, I0 held at the cell calibration's 0.1. At I = I0
  // the Jop law is (mu_s + mu_2) / 2 = 0.6; at I = 1, 0.3 + 0.6 / 1.1.
  silo::VerdictRun dis{"d", "mu_of_I", "discharge", {{"rheology.mu_2", 0.9}, {"rheology.mu_s", 0.3}}, "test", {},
                       {{"rheology.I0", 0.1}}};
  const nlohmann::json c = sc::verdict_run_curves(case_file, dis);
  ASSERT_EQ(c["I"].size(), 51u);
  EXPECT_NEAR(c["mu"][30].get<double>(), 0.6, 1e-12);
  EXPECT_NEAR(c["mu"][40].get<double>(), 0.3 + 0.6 / 1.1, 1e-12);
  EXPECT_DOUBLE_EQ(c["phi"][30].get<double>(), 0.84);  // incompressible: bulk_density(case), phi0
  EXPECT_EQ(c["model"], "mu_of_I");
  EXPECT_DOUBLE_EQ(c["parameters"]["I0"].get<double>(), 0.1);
  // The case's own run, as a continuum summary records it (bare keys, its bulk_density): the
  // literature mu(I) (0.32, 0.60, 0.40) at I = 1 is 0.32 + 0.28 / 1.4 = 0.52.
  silo::VerdictRun lit{"c", "mu_of_I", "case", {{"mu_s", 0.32}, {"mu_2", 0.6}, {"I0", 0.4}, {"bulk_density", 0.82},
                                                 {"regularisation", "clamp"}, {"model", "mu_of_I"}}, "test", {}, {}};
  const nlohmann::json l = sc::verdict_run_curves(case_file, lit);
  EXPECT_NEAR(l["mu"][40].get<double>(), 0.52, 1e-12);
  EXPECT_DOUBLE_EQ(l["phi"][0].get<double>(), 0.82);
  // The compressible model: Phi(I_phi) = (phi_max + phi_min) / 2 = 0.72 with I_phi = 1.
  silo::VerdictRun phi{"p", "mu_of_I_phi_of_I", "cells",
                       {{"rheology.phi_min", 0.6}, {"rheology.phi_max", 0.84}, {"rheology.I_phi", 1.0}}, "test", {}, {}};
  const nlohmann::json p = sc::verdict_run_curves(case_file, phi);
  EXPECT_NEAR(p["phi"][40].get<double>(), 0.72, 1e-12);
  EXPECT_NEAR(p["phi"][30].get<double>(), 0.84 - 0.24 * 0.1 / 1.1, 1e-12);
  // The nonlocal model's local law mu_s + b I, b = (mu_2 - mu_s) / I0 = 0.7 for the case's values.
  silo::VerdictRun nl{"n", "nonlocal", "case", nlohmann::json::object(), "test", {}, {}};
  const nlohmann::json n = sc::verdict_run_curves(case_file, nl);
  EXPECT_NEAR(n["mu"][30].get<double>(), 0.32 + 0.7 * 0.1, 1e-12);
  // A parameter the model refuses (mu_2 below mu_s) throws, naming the key.
  silo::VerdictRun bad{"b", "mu_of_I", "discharge", {{"rheology.mu_2", 0.1}}, "test", {}, {}};
  EXPECT_THROW((void)sc::verdict_run_curves(case_file, bad), silo::CaseError);
  std::filesystem::remove_all(dir);
}
