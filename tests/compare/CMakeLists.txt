# Tests of silo::compare (see cmake/SiloflowTest.cmake for labels).
siloflow_add_test(test_compare_field_io SOURCES test_field_io.cpp LABELS unit LIBS silo::compare
                  TIMEOUT 60)
siloflow_add_test(test_compare_derived_fields SOURCES test_derived_fields.cpp LABELS unit
                  LIBS silo::compare TIMEOUT 60)
siloflow_add_test(test_compare_transition_point SOURCES test_transition_point.cpp LABELS unit
                  LIBS silo::compare TIMEOUT 60)
siloflow_add_test(test_compare_block_average SOURCES test_block_average.cpp LABELS unit
                  LIBS silo::compare TIMEOUT 60)
siloflow_add_test(test_compare_fits SOURCES test_fits.cpp LABELS unit LIBS silo::compare
                  TIMEOUT 60)
siloflow_add_test(test_compare_sweep_file SOURCES test_sweep_file.cpp LABELS unit LIBS silo::compare
                  TIMEOUT 60)
add_dependencies(test_compare_sweep_file siloflow)  # the command-line test runs the program
siloflow_add_test(test_compare_sweep_fits SOURCES test_sweep_fits.cpp LABELS unit LIBS silo::compare
                  TIMEOUT 60)
siloflow_add_test(test_compare_calibration SOURCES test_calibration.cpp LABELS unit
                  LIBS silo::compare TIMEOUT 60)
# The cell calibration of each model; links the continuum to check the laws against its models,
# and runs the program for the command line.
siloflow_add_test(test_compare_cell_calibration SOURCES test_cell_calibration.cpp LABELS unit
                  LIBS silo::compare silo::continuum TIMEOUT 120)
add_dependencies(test_compare_cell_calibration siloflow)
# A tiny sweep through the program: points, fits, restart, report.
siloflow_add_test(test_compare_sweep_run SOURCES test_sweep_run.cpp LABELS case
                  LIBS silo::compare TIMEOUT 180)
add_dependencies(test_compare_sweep_run siloflow)
# Provenance, the output lock, explained nulls, number text; runs the program for --version and a
# busy --out.
siloflow_add_test(test_compare_outputs SOURCES test_outputs.cpp LABELS unit LIBS silo::compare
                  TIMEOUT 120)
add_dependencies(test_compare_outputs siloflow)
siloflow_add_test(test_compare_side_by_side SOURCES test_side_by_side.cpp LABELS unit LIBS silo::compare
                  TIMEOUT 60)
siloflow_add_test(test_compare_outlet_profile SOURCES test_outlet_profile.cpp LABELS unit
                  LIBS silo::compare TIMEOUT 60)
# The discharge calibration's algebra, cache and refusals with an analytic stand-in solver.
siloflow_add_test(test_compare_discharge_calibration SOURCES test_discharge_calibration.cpp LABELS unit
                  LIBS silo::compare TIMEOUT 60)
# The discharge calibration through the program on a tiny silo: round trips, cache, refusals.
siloflow_add_test(test_compare_discharge_calibration_run SOURCES test_discharge_calibration_run.cpp LABELS case
                  LIBS silo::compare TIMEOUT 300)
add_dependencies(test_compare_discharge_calibration_run siloflow)
target_compile_definitions(test_compare_discharge_calibration_run PRIVATE SILOFLOW_MPIEXEC="${MPIEXEC_EXECUTABLE}")
# The verdict against hand-computed agreement, chi2, goal and ranking.
siloflow_add_test(test_compare_verdict SOURCES test_verdict.cpp LABELS unit LIBS silo::compare TIMEOUT 60)
# run and sweep --calibrated --target discharge through the program on a tiny silo, and
# [rheology] from.
siloflow_add_test(test_compare_calibrated_run SOURCES test_calibrated_run.cpp LABELS case
                  LIBS silo::compare TIMEOUT 300)
add_dependencies(test_compare_calibrated_run siloflow)
# The largest-first assignment of a sweep's DEM runs to MPI ranks and its makespan.
siloflow_add_test(test_compare_sweep_assignment SOURCES test_sweep_assignment.cpp LABELS unit
                  LIBS silo::compare TIMEOUT 60)
# A tiny DEM sweep under mpirun -np 4 against the same sweep run serially: the runs spread over the
# ranks, the fits, summaries and fields bit for bit the serial ones.
siloflow_add_test(test_compare_sweep_mpi SOURCES test_sweep_mpi.cpp LABELS mpi
                  LIBS silo::compare TIMEOUT 300)
target_compile_definitions(test_compare_sweep_mpi PRIVATE SILOFLOW_MPIEXEC="${MPIEXEC_EXECUTABLE}")
add_dependencies(test_compare_sweep_mpi siloflow)
# SIGTERM to `siloflow continuum` and `calibrate --target discharge` on a tiny silo: exit 130, the
# message, nothing written, and the calibration resumed from its cached solves.
siloflow_add_test(test_compare_continuum_stop SOURCES test_continuum_stop.cpp LABELS case
                  LIBS silo::compare TIMEOUT 120)
add_dependencies(test_compare_continuum_stop siloflow)
