# The siloflow command line: dem, continuum, run, sweep, calibrate, report, check, bench.
file(GLOB APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(siloflow ${APP_SOURCES})
target_link_libraries(siloflow PRIVATE silo::dem silo::continuum silo::compare CLI11::CLI11
  siloflow_warnings siloflow_sanitizers siloflow_arch)
set_target_properties(siloflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_compile_definitions(siloflow PRIVATE SILOFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
