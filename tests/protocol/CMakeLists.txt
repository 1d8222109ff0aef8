# Protocol-level tests that link the protocol library (and what lies below it) only.
add_executable(physics_replay_test physics_replay_test.cc ../test_util.cc)
target_link_libraries(physics_replay_test PRIVATE pcid_protocol PkgConfig::BLOSC GTest::gtest_main
                                                  pcid_warnings)
target_compile_definitions(physics_replay_test PRIVATE PCID_TEST_DATA_DIR="${PCID_TEST_DATA_DIR}"
                                                       PCID_BINARY="$<TARGET_FILE:pcid>")
add_dependencies(physics_replay_test pcid)
gtest_discover_tests(physics_replay_test DISCOVERY_TIMEOUT 60)
