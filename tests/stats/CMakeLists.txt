# Stats: metrics, operating points, intervals and the bootstrap. Links pcid_stats only.
pcid_test(stats_test SOURCES stats_test.cc LIBS pcid_stats)
pcid_test(intervals_test SOURCES intervals_test.cc LIBS pcid_stats)
# The scikit-learn comparison runs sklearn_roc_reference.py (beside this file) with
# PCID_TEST_PYTHON; it skips when numpy or scikit-learn is missing.
pcid_test(operating_point_test SOURCES operating_point_test.cc LIBS pcid_stats pcid_test_util)
target_compile_definitions(operating_point_test PRIVATE PCID_PYTHON="${PCID_TEST_PYTHON}")
pcid_test(conformal_test SOURCES conformal_test.cc LIBS pcid_stats)
