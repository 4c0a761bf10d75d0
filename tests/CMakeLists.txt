# Tests are grouped by module; each folder registers its binaries through siloflow_add_test.
add_subdirectory(compare)
add_subdirectory(dem)
add_subdirectory(continuum)
add_subdirectory(report)
