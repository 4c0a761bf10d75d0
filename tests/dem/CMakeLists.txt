# Tests of silo::dem (labels: verify = physics.md section 6, unit, case = whole small silos).
siloflow_add_test(test_dem_contact SOURCES test_contact_verification.cpp LABELS verify LIBS silo::dem)
siloflow_add_test(test_dem_silo SOURCES test_silo_balances.cpp LABELS verify;case LIBS silo::dem)
siloflow_add_test(test_case_validation SOURCES test_case_validation.cpp LABELS unit LIBS silo::dem)
add_dependencies(test_case_validation siloflow)  # the command-line test runs the program
siloflow_add_test(test_dem_coarse_graining SOURCES test_coarse_graining.cpp LABELS verify LIBS silo::dem)
siloflow_add_test(test_dem_checkpoint SOURCES test_checkpoint.cpp LABELS case LIBS silo::dem)
siloflow_add_test(test_dem_mpi SOURCES test_mpi_ensemble.cpp LABELS mpi LIBS silo::dem
                  NO_GTEST_MAIN MPI_RANKS 2)
siloflow_add_test(test_dem_pair_forces SOURCES test_pair_forces.cpp LABELS verify LIBS silo::dem)
siloflow_add_test(test_dem_cg_kernels SOURCES test_cg_kernels.cpp LABELS verify LIBS silo::dem)
siloflow_add_test(test_dem_threads_per_run SOURCES test_threads_per_run.cpp LABELS case LIBS silo::dem)
