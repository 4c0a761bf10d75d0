// MPI-serial identity (issue 3): an ensemble spread over the ranks equals the serial ensemble
// of the same seeds, to the last bit. Run under mpirun -np 2 (label mpi).
#include <gtest/gtest.h>
#include <mpi.h>

#include "dem/dem_run.hpp"

namespace silo::dem {
namespace {

TEST(MpiEnsemble, RanksGiveTheSerialResult) {
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  ASSERT_GE(size, 2) << "run with mpirun -np 2";
  Case c;
  c.silo.width = 16;
  c.silo.orifice = 6;
  c.silo.fill_height = 10;
  c.dem.runs = 3;
  c.dem.settle_time = 10;
  c.dem.transient_time = 2;
  c.dem.average_time = 3;
  c.dem.block_time = 0.75;
  EnsembleControl spread;
  spread.rank = rank;
  spread.ranks = size;
  const EnsembleResult parallel = run_ensemble(c, 1, nullptr, spread);
  if (rank != 0) {
    EXPECT_TRUE(parallel.runs.empty());
    return;
  }
  const EnsembleResult serial = run_ensemble(c, 2, nullptr);
  EXPECT_EQ(parallel.mass_flow_rate, serial.mass_flow_rate);
  EXPECT_EQ(parallel.mass_flow_rate_stderr, serial.mass_flow_rate_stderr);
  EXPECT_EQ(parallel.phi0, serial.phi0);
  for (const auto& [name, field] : serial.fields.fields.fields) {
    const auto& other = parallel.fields.fields.at(name);
    for (std::size_t k = 0; k < field.value.size(); ++k) {
      if (std::isnan(field.value[k])) EXPECT_TRUE(std::isnan(other.value[k])) << name;
      else EXPECT_EQ(other.value[k], field.value[k]) << name << " cell " << k;
    }
  }
}

}  // namespace
}  // namespace silo::dem

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int failed = RUN_ALL_TESTS();
  int any = failed;
  MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  MPI_Finalize();
  return any;
}
