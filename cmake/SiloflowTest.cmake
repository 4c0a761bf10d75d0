# siloflow_add_test(NAME SOURCES a.cpp ... LABELS unit;verify LIBS silo::dem [MPI_RANKS n] [TIMEOUT s]
#                   [NO_GTEST_MAIN])
# One helper registers every GoogleTest binary with its ctest labels (unit, verify, case, slow, mpi,
# validation). CI runs everything except the slow and validation labels.
function(siloflow_add_test name)
  cmake_parse_arguments(T "NO_GTEST_MAIN" "MPI_RANKS;TIMEOUT" "SOURCES;LABELS;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  # NO_GTEST_MAIN: the test brings its own main() (e.g. one that opens a PETSc session).
  if(T_NO_GTEST_MAIN)
    set(T_MAIN "")
  else()
    set(T_MAIN GTest::gtest_main)
  endif()
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest ${T_MAIN}
                        siloflow_warnings siloflow_sanitizers siloflow_arch)
  target_compile_definitions(${name} PRIVATE
    SILOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SILOFLOW_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(T_MPI_RANKS)
    add_test(NAME ${name} COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${T_MPI_RANKS}
             --oversubscribe $<TARGET_FILE:${name}>)
  else()
    add_test(NAME ${name} COMMAND ${name})
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
    ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
endfunction()
find_package(GTest REQUIRED)
