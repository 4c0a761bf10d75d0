# Tests of silo::continuum (see cmake/SiloflowTest.cmake for labels).
siloflow_add_test(continuum_rheology_test SOURCES rheology_test.cpp LABELS unit LIBS silo::continuum)
siloflow_add_test(continuum_verify_test SOURCES verify_test.cpp petsc_main.cpp LABELS verify
                  LIBS silo::continuum NO_GTEST_MAIN TIMEOUT 300)
siloflow_add_test(continuum_mpi_test SOURCES mpi_test.cpp petsc_main.cpp LABELS mpi
                  LIBS silo::continuum NO_GTEST_MAIN MPI_RANKS 2 TIMEOUT 300)
siloflow_add_test(continuum_demo_benchmark SOURCES demo_benchmark_test.cpp petsc_main.cpp LABELS slow
                  LIBS silo::continuum NO_GTEST_MAIN TIMEOUT 900)
siloflow_add_test(continuum_rheology_model_test SOURCES rheology_model_test.cpp LABELS unit
                  LIBS silo::continuum)
add_dependencies(continuum_rheology_model_test siloflow)  # the command-line test runs the program
siloflow_add_test(continuum_fluidity_test SOURCES fluidity_test.cpp petsc_main.cpp LABELS verify
                  LIBS silo::continuum NO_GTEST_MAIN TIMEOUT 300)
siloflow_add_test(continuum_wall_law_test SOURCES wall_law_test.cpp petsc_main.cpp LABELS verify
                  LIBS silo::continuum NO_GTEST_MAIN TIMEOUT 300)
siloflow_add_test(continuum_wall_law_fit_test SOURCES wall_law_fit_test.cpp LABELS unit LIBS silo::continuum)
siloflow_add_test(continuum_steady_verify_test SOURCES steady_verify_test.cpp petsc_main.cpp LABELS verify
                  LIBS silo::continuum NO_GTEST_MAIN TIMEOUT 300)
siloflow_add_test(continuum_model_verify_test SOURCES model_verify_test.cpp petsc_main.cpp LABELS verify
                  LIBS silo::continuum NO_GTEST_MAIN TIMEOUT 300)
siloflow_add_test(continuum_viscous_tangent_test SOURCES viscous_tangent_test.cpp petsc_main.cpp LABELS unit
                  LIBS silo::continuum NO_GTEST_MAIN TIMEOUT 120)
siloflow_add_test(continuum_stall_detector_test SOURCES stall_detector_test.cpp LABELS unit LIBS silo::continuum)
siloflow_add_test(continuum_dilatancy_transport_test SOURCES dilatancy_transport_test.cpp LABELS unit
                  LIBS silo::continuum)
