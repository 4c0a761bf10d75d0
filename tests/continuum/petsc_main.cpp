// main() for the tests that need PETSc: one PetscSession around all GoogleTest cases.
#include <gtest/gtest.h>
#include <mpi.h>

#include "continuum/continuum_run.hpp"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  silo::continuum::PetscSession session(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  if (rank != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  return RUN_ALL_TESTS();
}
