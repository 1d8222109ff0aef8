include(GoogleTest)

# Tests that read the real PushT data look in PCID_DATA_DIR (environment) or, by default, the
# shared folder beside the checkout; they skip with a message when it is absent.
set(PCID_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data/pusht")

function(pcid_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE pcid_runner pcid_reports PkgConfig::BLOSC GTest::gtest_main
                                        pcid_warnings)
  target_compile_definitions(${name} PRIVATE PCID_TEST_DATA_DIR="${PCID_TEST_DATA_DIR}"
                                             PCID_BINARY="$<TARGET_FILE:pcid>"
                                             PCID_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

pcid_test(stats_test stats_test.cc)
pcid_test(perturb_test perturb_test.cc)
pcid_test(empirical_test empirical_test.cc)
pcid_test(data_test data_test.cc test_util.cc)
pcid_test(config_test config_test.cc)
pcid_test(protocol_test protocol_test.cc test_util.cc)
add_dependencies(protocol_test pcid)
pcid_test(predictors_test predictors_test.cc)
# Selected outputs of a network against full calls, bit for bit.
pcid_test(selective_predict_test selective_predict_test.cc)
pcid_test(monitor_test monitor_test.cc test_util.cc)
# c_limit, the horizon-causal network and d_consist on hand-made cases.
pcid_test(audit_test audit_test.cc)
pcid_test(intervals_test intervals_test.cc)
# The scikit-learn comparison runs tests/sklearn_roc_reference.py with this interpreter (one with
# numpy and scikit-learn, e.g. Debian's python3-sklearn); it skips when either is missing.
set(PCID_TEST_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python with scikit-learn for the tests")
pcid_test(operating_point_test operating_point_test.cc test_util.cc)
target_compile_definitions(operating_point_test PRIVATE PCID_PYTHON="${PCID_TEST_PYTHON}")
pcid_test(reports_test reports_test.cc paper_refs.cc test_util.cc)
pcid_test(regression_test regression_test.cc test_util.cc)
add_dependencies(regression_test pcid)
pcid_test(hdf5_test hdf5_test.cc test_util.cc)
target_link_libraries(hdf5_test PRIVATE HDF5::HDF5)  # the test writes its fixtures with the C API
pcid_test(resume_test resume_test.cc test_util.cc)
add_dependencies(resume_test pcid)
pcid_test(schema_test schema_test.cc test_util.cc)
pcid_test(citations_test citations_test.cc paper_refs.cc)
pcid_test(replicate_test replicate_test.cc test_util.cc)
pcid_test(compat_test compat_test.cc)
pcid_test(sweep_test sweep_test.cc test_util.cc)
add_dependencies(sweep_test pcid)
# A sweep through a real single-node Slurm started by the test (scripts/slurm-local.sh): job
# array, a killed task resubmitted, merge, rows equal to `pcid run --seeds`. Skipped (exit 77)
# where Slurm cannot start; `scripts/install-deps.sh --slurm` installs slurm-wlm and munge.
add_test(NAME slurm_sweep COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm/sweep_test.sh
                                  $<TARGET_FILE:pcid>)
set_tests_properties(slurm_sweep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
pcid_test(float_fit_test float_fit_test.cc)
# A 3-D simulated robot run end to end from zarr and from HDF5 holding the same frames.
pcid_test(any_robot_test any_robot_test.cc test_util.cc)
target_link_libraries(any_robot_test PRIVATE HDF5::HDF5)  # the test writes its HDF5 file
add_subdirectory(physics)
add_subdirectory(protocol)
