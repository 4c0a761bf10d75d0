// `mpirun -np 4 siloflow sweep` on a tiny DEM-only sweep (W = 16, H = 10, D = 5, 6, 7, 3 runs each
// of a few time units) against the same sweep run serially on 2 threads: the 9 (point, run) pairs
// are spread over the 4 ranks largest first (compare/sweep/sweep_assignment.hpp), each point's
// ensemble is assembled once all its runs exist, and fits.json, every dem/summary.json and every
// dem/fields.h5 equal the serial ones bit for bit (only timings and dates differ). A point equals
// `siloflow dem` of its case (its ensemble run in one go). A point whose DEM results are removed is
// run again under mpirun, alone, to the same numbers. A sweep interrupted (SIGINT) on 2 ranks once
// a run is finished continues on 3 ranks without rerunning the finished runs, to the same numbers.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <set>
#include <tuple>

#include <nlohmann/json.hpp>

#include "compare/fields/field_io.hpp"
#include "compare/sweep/sweep_assignment.hpp"
#include "run_program.hpp"

namespace {

namespace fs = std::filesystem;

using silo::testing::Invocation;
using silo::testing::read;
using silo::testing::run_command;
using silo::testing::siloflow;

const std::vector<std::string> kPoints{"H10_D5", "H10_D6", "H10_D7"};
constexpr int kRuns = 3, kRanks = 4;

Invocation mpirun_siloflow(int ranks, const std::string& args, const fs::path& log) {
  return run_command(std::string(SILOFLOW_MPIEXEC) + " -np " + std::to_string(ranks) + " --oversubscribe " +
                         SILOFLOW_BINARY_DIR + "/bin/siloflow " + args,
                     log);
}

// A summary without what differs between two runs of the same numbers: wall times, throughput
// and the provenance's date.
nlohmann::json without_timings(nlohmann::json j) {
  j.erase("wall_seconds");
  j.erase("particle_steps_per_second");
  if (j.contains("per_run"))
    for (auto& r : j["per_run"]) r.erase("wall_seconds");
  if (j.contains("provenance")) j["provenance"].erase("created_utc");
  return j;
}

nlohmann::json dem_summary(const fs::path& point) {
  return without_timings(nlohmann::json::parse(read(point / "dem" / "summary.json")));
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

// Every field's values and standard errors and every table's columns, bit for bit (NaN included).
void expect_same_fields(const fs::path& a, const fs::path& b) {
  nlohmann::json attrs_a, attrs_b;
  std::vector<silo::NamedTable> tables_a, tables_b;
  const silo::FieldSet fa = silo::read_fields_h5(a, &attrs_a, &tables_a);
  const silo::FieldSet fb = silo::read_fields_h5(b, &attrs_b, &tables_b);
  ASSERT_EQ(fa.fields.size(), fb.fields.size()) << a;
  for (const auto& [name, field] : fa.fields) {
    ASSERT_TRUE(fb.has(name)) << b << " " << name;
    EXPECT_TRUE(same_bits(field.value, fb.at(name).value)) << a << " " << name;
    EXPECT_TRUE(same_bits(field.stderr_value, fb.at(name).stderr_value)) << a << " " << name << " stderr";
  }
  ASSERT_EQ(tables_a.size(), tables_b.size()) << a;
  for (std::size_t t = 0; t < tables_a.size(); ++t) {
    ASSERT_EQ(tables_a[t].columns.size(), tables_b[t].columns.size()) << tables_a[t].name;
    for (std::size_t c = 0; c < tables_a[t].columns.size(); ++c)
      EXPECT_TRUE(same_bits(tables_a[t].columns[c], tables_b[t].columns[c])) << a << " " << tables_a[t].name << " " << c;
  }
  EXPECT_EQ(without_timings(attrs_a["summary"]), without_timings(attrs_b["summary"])) << a;
}

// (point, run from 0, rank) of every "DEM run R/N done ... (rank K)" line of a sweep's output.
std::set<std::tuple<std::size_t, std::int64_t, int>> runs_done(const std::string& output) {
  const std::regex line(R"(point H = 10, D = (\d+): DEM run (\d+)/\d+ done in \S+ \(rank (\d+)\))");
  std::set<std::tuple<std::size_t, std::int64_t, int>> out;
  for (auto it = std::sregex_iterator(output.begin(), output.end(), line); it != std::sregex_iterator(); ++it)
    out.insert({std::stoul((*it)[1]) - 5, std::stoll((*it)[2]) - 1, std::stoi((*it)[3])});
  return out;
}

class SweepMpi : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() /
           ("siloflow_sweep_mpi_test_" + std::to_string(std::hash<std::string>{}(SILOFLOW_BINARY_DIR) % 1000000));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream(dir_ / "base.toml") << "[silo]\nwidth = 16.0\norifice = 6.0\nfill_height = 10.0\n"
                                         "[dem]\nruns = 3\nsettle_time = 5.0\ntransient_time = 2.0\n"
                                         "average_time = 3.0\nsample_interval = 0.25\nblock_time = 1.0\n";
    std::ofstream(dir_ / "tiny.toml") << "[sweep]\nbase = \"base.toml\"\norifice = [5, 6, 7]\n"
                                         "fill_height = [10]\ncontinuum = false\n";
    serial_ = siloflow(sweep_args("serial") + " -j 2", dir_ / "serial.log");
    parallel_ = mpirun_siloflow(kRanks, sweep_args("mpi"), dir_ / "mpi.log");
  }
  static std::string sweep_args(const std::string& out) {
    return "sweep '" + (dir_ / "tiny.toml").string() + "' --out '" + (dir_ / out).string() + "' --no-report";
  }
  static fs::path dir_;
  static Invocation serial_, parallel_;
};
fs::path SweepMpi::dir_;
Invocation SweepMpi::serial_, SweepMpi::parallel_;

TEST_F(SweepMpi, RunsAreSpreadOverTheRanksLargestFirst) {
  ASSERT_EQ(serial_.status, 0) << serial_.output;
  ASSERT_EQ(parallel_.status, 0) << parallel_.output;
  // Equal points (same grains and times): the assignment deals the runs round the ranks, so every
  // point's runs land on three different ranks, which k % P by point would never do.
  std::vector<silo::SweepRunTask> tasks;
  for (std::size_t k = 0; k < kPoints.size(); ++k)
    for (std::int64_t r = 0; r < kRuns; ++r) tasks.push_back({k, r, 1.0});
  const auto a = silo::assign_largest_first(tasks, kRanks);
  std::set<std::tuple<std::size_t, std::int64_t, int>> expected;
  for (int rank = 0; rank < kRanks; ++rank)
    for (const auto& t : a.ranks[static_cast<std::size_t>(rank)]) expected.insert({t.point, t.run, rank});
  EXPECT_EQ(runs_done(parallel_.output), expected) << parallel_.output;
  std::set<int> ranks_of_point_0;
  for (const auto& [point, run, rank] : expected)
    if (point == 0) ranks_of_point_0.insert(rank);
  EXPECT_EQ(ranks_of_point_0.size(), 3u);
}

TEST_F(SweepMpi, FitsSummariesAndFieldsEqualTheSerialSweep) {
  ASSERT_EQ(serial_.status, 0) << serial_.output;
  ASSERT_EQ(parallel_.status, 0) << parallel_.output;
  auto fits_serial = nlohmann::json::parse(read(dir_ / "serial" / "compare" / "fits.json"));
  auto fits_mpi = nlohmann::json::parse(read(dir_ / "mpi" / "compare" / "fits.json"));
  ASSERT_TRUE(fits_serial["beverloo"]["dem"][0]["C_prime"]["value"].is_number()) << fits_serial.dump();
  EXPECT_EQ(without_timings(fits_mpi), without_timings(fits_serial));
  for (const auto& p : kPoints) {
    const fs::path s = dir_ / "serial" / "points" / p, m = dir_ / "mpi" / "points" / p;
    EXPECT_EQ(dem_summary(m), dem_summary(s)) << p;
    EXPECT_EQ(dem_summary(m)["runs"], kRuns);
    expect_same_fields(m / "dem" / "fields.h5", s / "dem" / "fields.h5");
    EXPECT_FALSE(fs::exists(m / "dem" / "runs")) << "restart files left in " << m;
    EXPECT_FALSE(fs::exists(m / "dem" / "checkpoints")) << m;
  }
}

TEST_F(SweepMpi, APointEqualsItsEnsembleRunInOneGo) {
  ASSERT_EQ(parallel_.status, 0) << parallel_.output;
  const fs::path point = dir_ / "mpi" / "points" / "H10_D6";
  const Invocation dem = siloflow("dem '" + (point / "case.toml").string() + "' --out '" +
                                      (dir_ / "one_go").string() + "'",
                                  dir_ / "one_go.log");
  ASSERT_EQ(dem.status, 0) << dem.output;
  auto one_go = dem_summary(dir_ / "one_go"), spread = dem_summary(point);
  for (auto* j : {&one_go, &spread}) j->at("case").erase("case");  // its name and source file
  EXPECT_EQ(spread, one_go);
}

TEST_F(SweepMpi, ARemovedPointIsRunAgainAloneToTheSameNumbers) {
  ASSERT_EQ(parallel_.status, 0) << parallel_.output;
  const fs::path point = dir_ / "mpi" / "points" / "H10_D7";
  const auto before = dem_summary(point);
  for (const char* f : {"summary.json", "fields.h5", "fields.xmf"}) fs::remove(point / "dem" / f);
  const Invocation again = mpirun_siloflow(kRanks, sweep_args("mpi"), dir_ / "again.log");
  ASSERT_EQ(again.status, 0) << again.output;
  const auto done = runs_done(again.output);
  EXPECT_EQ(done.size(), static_cast<std::size_t>(kRuns)) << again.output;
  for (const auto& [p, run, rank] : done) EXPECT_EQ(p, 2u) << again.output;
  EXPECT_EQ(dem_summary(point), before);
}

TEST_F(SweepMpi, AnInterruptedSweepContinuesOnOtherRanksToTheSameNumbers) {
  ASSERT_EQ(serial_.status, 0) << serial_.output;
  const fs::path out = dir_ / "interrupted";
  // SIGINT to mpirun (forwarded to the ranks) once the first run is finished: the ranks checkpoint
  // the runs in progress and stop.
  const Invocation stopped = run_command(
      "( " + std::string(SILOFLOW_MPIEXEC) + " -np 2 --oversubscribe " + SILOFLOW_BINARY_DIR + "/bin/siloflow " +
          sweep_args("interrupted") + " & pid=$!; for i in $(seq 1 1200); do ls '" + out.string() +
          "'/points/*/dem/runs/*.done >/dev/null 2>&1 && break; sleep 0.05; done; kill -INT $pid; wait $pid )",
      dir_ / "interrupted.log");
  ASSERT_NE(stopped.output.find("done in"), std::string::npos) << stopped.output;
  const Invocation resumed = mpirun_siloflow(3, sweep_args("interrupted"), dir_ / "resumed.log");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  const auto finished_before = runs_done(stopped.output).size();
  EXPECT_EQ(runs_done(resumed.output).size() + finished_before, static_cast<std::size_t>(kRuns) * kPoints.size())
      << stopped.output << resumed.output;
  for (const auto& p : kPoints) EXPECT_EQ(dem_summary(out / "points" / p), dem_summary(dir_ / "serial" / "points" / p)) << p;
  EXPECT_EQ(without_timings(nlohmann::json::parse(read(out / "compare" / "fits.json"))),
            without_timings(nlohmann::json::parse(read(dir_ / "serial" / "compare" / "fits.json"))));
}

}  // namespace
