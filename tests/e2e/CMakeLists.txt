# End to end: tests that run the pcid binary (RUNS_BINARY) or span the whole stack. They may link
# any library but pcid_cli.
pcid_test(cli_test SOURCES cli_test.cc LIBS pcid_db pcid_data pcid_test_util RUNS_BINARY)
# Every stored row of tests/fixtures/regression.toml's run against tests/fixtures/regression_rows.txt.
pcid_test(regression_test SOURCES regression_test.cc LIBS pcid_db pcid_test_util RUNS_BINARY)
pcid_test(resume_test SOURCES resume_test.cc LIBS pcid_db pcid_test_util RUNS_BINARY)
pcid_test(sweep_test SOURCES sweep_test.cc LIBS pcid_runner pcid_reports pcid_test_util
          RUNS_BINARY)
pcid_test(physics_replay_cli_test SOURCES physics_replay_cli_test.cc LIBS pcid_protocol
                                                                         pcid_test_util RUNS_BINARY)
pcid_test(replicate_test SOURCES replicate_test.cc LIBS pcid_runner pcid_reports pcid_test_util)
pcid_test(citations_test SOURCES citations_test.cc LIBS pcid_test_paper_refs)
# A 3-D simulated robot run end to end from zarr and from HDF5 holding the same frames (the test
# writes its HDF5 file with the C API).
pcid_test(any_robot_test SOURCES any_robot_test.cc LIBS pcid_runner pcid_test_util pcid_test_zarr
                                                        HDF5::HDF5)
# A sweep through a real single-node Slurm started by the test (scripts/slurm-local.sh): job
# array, a killed task resubmitted, merge, rows equal to `pcid run --seeds`. Skipped (exit 77)
# where Slurm cannot start; `scripts/install-deps.sh --slurm` installs slurm-wlm and munge.
add_test(NAME slurm_sweep COMMAND ${PROJECT_SOURCE_DIR}/tests/slurm/sweep_test.sh
                                  $<TARGET_FILE:pcid>)
set_tests_properties(slurm_sweep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
# Every pcid command line and config key README.md and docs/ show is one pcid accepts, and
# docs/sweeps.md quotes the sweep-file format pcid sweep --help prints.
add_test(NAME docs_commands COMMAND ${PCID_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/docs_commands.py
                                    $<TARGET_FILE:pcid> ${PROJECT_SOURCE_DIR})
