# Tests of silo::dem (labels: verify = physics.md section 6, unit, case = whole small silos).
siloflow_add_test(test_dem_contact SOURCES test_contact_verification.cpp LABELS verify LIBS silo::dem)
