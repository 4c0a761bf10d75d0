# Tests of compare/report (Python figures and the HTML report), run with Debian's python3, which
# has numpy, matplotlib and h5py.
add_test(NAME test_report COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_report.py)
set_tests_properties(test_report PROPERTIES LABELS unit TIMEOUT 180)
