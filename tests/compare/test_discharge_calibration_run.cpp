// `siloflow calibrate DIR --target discharge` through the program, with the real continuum on a
// tiny silo (W = 16, H = 10, D = 4, 6, 8 at h = 0.5: ~0.2 s a solve): "DEM" results made by the
// continuum itself with known parameters are fitted back (a synthetic round trip per model), a
// rerun solves nothing, and the calibrations that cannot fit say why with exit 1.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "tests/compare/run_program.hpp"
#include "tests/compare/synthetic_discharge.hpp"

namespace fs = std::filesystem;
using silo::testing::read;
using silo::testing::run_command;
using silo::testing::siloflow;

namespace {

const fs::path kRoot = fs::temp_directory_path() / "siloflow_discharge_run_test";

// A sweep-like directory: points/P<D>/ with case.toml and a dem/summary.json holding the
// continuum's own observables with 1 % standard errors (synthetic_discharge.hpp).
fs::path make_synthetic(const std::string& name, const std::string& model, const std::string& truth_key,
                        double truth, const std::vector<int>& orifices, const std::string& extra_toml = "") {
  return silo::testing::make_synthetic_discharge(kRoot / name, model, truth_key, truth, orifices, extra_toml);
}

void round_trip(const std::string& model, const std::string& key, double truth, double start) {
  const fs::path dir = make_synthetic("round_trip_" + model, model, key, truth, {4, 6, 8});
  std::ofstream(dir / "start.toml") << "[" << key.substr(0, key.find('.')) << "]\n"
                                    << key.substr(key.find('.') + 1) << " = " << start << "\n";
  const auto r = siloflow("calibrate '" + dir.string() + "' --target discharge --model " + model + " --free " + key +
                              " --start '" + (dir / "start.toml").string() + "'",
                          dir / "calibrate.log");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(read(dir / "calibration" / model / "discharge.json"));
  ASSERT_EQ(j["status"], "ok");
  const auto& p = j["parameters"][0];
  EXPECT_EQ(p["key"], key);
  const double value = p["value"].get<double>(), err = p["stderr"].get<double>();
  // Exact synthetic data: the fit must come back to the truth within one standard error; the
  // solves start from other solutions (warm starts), so the "data" are reproduced only to the
  // solver's tolerance, far below the 1 % errors.
  EXPECT_LT(std::abs(value - truth), err) << model << ": " << value << " +- " << err << " against " << truth;
  EXPECT_GT(err, 0);
  EXPECT_TRUE(fs::exists(dir / "calibration" / model / "rheology.toml"));
  EXPECT_NE(read(dir / "calibration" / model / "rheology.toml").find("[rheology]"), std::string::npos);

  // The same command again: every solve is in the cache.
  const auto again = siloflow("calibrate '" + dir.string() + "' --target discharge --model " + model + " --free " + key +
                                  " --start '" + (dir / "start.toml").string() + "'",
                              dir / "again.log");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find(" 0 solves made"), std::string::npos) << again.output;
  const auto j2 = nlohmann::json::parse(read(dir / "calibration" / model / "discharge.json"));
  EXPECT_DOUBLE_EQ(j2["parameters"][0]["value"].get<double>(), value);
}

}  // namespace

TEST(DischargeCalibrationRun, MuOfIRoundTripRecoversMu2) { round_trip("mu_of_I", "rheology.mu_2", 0.75, 0.6); }

TEST(DischargeCalibrationRun, NonlocalRoundTripRecoversTheAmplitude) {
  round_trip("nonlocal", "rheology.nonlocal_A", 0.48, 0.8);
}

// The dilatancy rate model through its critical state's phi_min, which sets the outlet density
// and so m_f (its K moves m_f by 0.2 % from 1 to 5 on the demo: not identifiable from m_f).
TEST(DischargeCalibrationRun, DilatancyRateRoundTripRecoversPhiMin) {
  round_trip("mu_of_I_dilatancy", "rheology.phi_min", 0.60, 0.66);
}

TEST(DischargeCalibrationRun, UnderMpirunEachRankCachesItsSolvesAndTheFitIsTheSerialOne) {
  const fs::path dir = make_synthetic("mpi", "mu_of_I", "rheology.mu_2", 0.75, {4, 6, 8});
  std::ofstream(dir / "start.toml") << "[rheology]\nmu_2 = 0.6\n";
  const std::string args = "calibrate '" + dir.string() + "' --target discharge --model mu_of_I --free rheology.mu_2 "
                           "--start '" + (dir / "start.toml").string() + "'";
  ASSERT_EQ(siloflow(args, dir / "serial.log").status, 0);
  const auto serial = nlohmann::json::parse(read(dir / "calibration" / "mu_of_I" / "discharge.json"));
  fs::remove_all(dir / "calibration");
  const std::string mpirun = std::string(SILOFLOW_MPIEXEC) + " -np 2 --oversubscribe " + SILOFLOW_BINARY_DIR + "/bin/siloflow ";
  const auto r = run_command(mpirun + args, dir / "mpi.log");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(read(dir / "calibration" / "mu_of_I" / "discharge.json"));
  ASSERT_EQ(j["status"], "ok");
  // The points' warm starts differ between the two layouts (rank 1 solves D = 6 alone), so the
  // solutions agree to the steady solver's tolerance (1e-5), far inside the 1 % data errors.
  const double v = j["parameters"][0]["value"].get<double>(), e = j["parameters"][0]["stderr"].get<double>();
  EXPECT_LT(std::abs(v - serial["parameters"][0]["value"].get<double>()), 0.01 * e);
  // Every solve made is in the cache (rank 1's written by rank 1 as it finished), and a rerun
  // under mpirun solves nothing.
  std::size_t made = 0;
  for (const auto& sv : j["solves"])
    if (!sv["cached"].get<bool>()) {
      ++made;
      EXPECT_TRUE(fs::exists(dir / "calibration" / "mu_of_I" / "solves" / (sv["key"].get<std::string>() + ".json")))
          << sv["point"];
    }
  EXPECT_GT(made, 0u);
  const auto again = run_command(mpirun + args, dir / "mpi_again.log");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find(" 0 solves made"), std::string::npos) << again.output;
}

TEST(DischargeCalibrationRun, MoreParametersThanPointsIsRefusedWithExit1AndTheReason) {
  const fs::path dir = make_synthetic("too_many", "mu_of_I", "rheology.mu_2", 0.75, {6});
  const auto r = siloflow("calibrate '" + dir.string() + "' --target discharge --free rheology.mu_2,rheology.mu_s",
                          dir / "calibrate.log");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("cannot fit 2 free parameter(s) to 1 residual(s)"), std::string::npos) << r.output;
}

TEST(DischargeCalibrationRun, ASolveThatFailsSaysSoWithExit1) {
  // The compressible model with the central (averaged) face density of its mass flux does not
  // converge on this silo at h = 0.5 (docs/continuum-numerics.md section 12; the model test
  // CompressibleSiloConvergesAtHalfCellWithTheDonorCellMassFlux checks that it fails): the
  // calibration must stop at the first solve, naming the point, and the batch's later point is not
  // solved at all (one failure ends the calibration either way).
  const fs::path dir = make_synthetic("fails", "mu_of_I", "rheology.mu_2", 0.75, {6, 8},
                                      "[continuum.petsc]\nsteady_mass_flux = \"central\"\n");
  const auto f = siloflow("calibrate '" + dir.string() + "' --target discharge --model mu_of_I_phi_of_I --free rheology.mu_2",
                          dir / "calibrate.log");
  EXPECT_EQ(f.status, 1) << f.output;
  EXPECT_NE(f.output.find("cannot fit: the continuum solve of P6"), std::string::npos) << f.output;
  const std::string log = read(dir / "calibration" / "mu_of_I_phi_of_I" / "solver_rank0.log");
  std::size_t solves = 0;
  for (std::size_t at = log.find("== "); at != std::string::npos; at = log.find("\n== ", at + 1)) ++solves;
  EXPECT_EQ(solves, 1u) << "only the failed solve is made:\n" << log.substr(0, 2000);
}

TEST(DischargeCalibrationRun, InvalidInputIsExit2NamingTheOption) {
  const fs::path dir = make_synthetic("invalid", "mu_of_I", "rheology.mu_2", 0.75, {6});
  auto r = siloflow("calibrate '" + dir.string() + "' --target discharge --free rheology.no_such_key", dir / "a.log");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--free"), std::string::npos) << r.output;
  r = siloflow("calibrate '" + dir.string() + "' --target discharge --free rheology.mu_2 --bound rheology.mu_2=1:0.5",
               dir / "b.log");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("rheology.mu_2"), std::string::npos) << r.output;
  r = siloflow("calibrate '" + dir.string() + "' --target discharge --targets m_f,flow", dir / "c.log");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("flow"), std::string::npos) << r.output;
  // A joint calibration's further directory: one that is not a result or sweep directory, and DIR
  // itself again (its points would count twice), each named.
  const fs::path missing = dir / "no_such_sweep";
  r = siloflow("calibrate '" + dir.string() + "' --target discharge --with '" + missing.string() + "'", dir / "d.log");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(missing.string()), std::string::npos) << r.output;
  r = siloflow("calibrate '" + dir.string() + "' --target discharge --with '" + dir.string() + "/'", dir / "e.log");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--with"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "calibration" / "mu_of_I" / "discharge.json")) << "nothing written on invalid input";
  EXPECT_FALSE(fs::exists(dir / "calibration" / "mu_of_I+invalid")) << "nothing written on invalid input";
}
