# Runner: whole runs in this process (ExecuteRun), the sweep file's expansion and the replication
# study's hypotheses file. Links pcid_runner.
pcid_test(protocol_test SOURCES protocol_test.cc LIBS pcid_runner pcid_test_util)
pcid_test(sweep_file_test SOURCES sweep_file_test.cc LIBS pcid_runner pcid_test_util)
pcid_test(hypotheses_test SOURCES hypotheses_test.cc LIBS pcid_runner pcid_test_util)
pcid_test(import_scores_test SOURCES import_scores_test.cc LIBS pcid_runner pcid_test_util)
pcid_test(closed_loop_test SOURCES closed_loop_test.cc LIBS pcid_runner pcid_closed_loop pcid_test_util)
# Its scikit-learn comparison runs sklearn_closed_loop.py (beside this file) with PCID_TEST_PYTHON.
target_compile_definitions(closed_loop_test PRIVATE PCID_PYTHON="${PCID_TEST_PYTHON}")
