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
