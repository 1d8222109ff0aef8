# Physics: PushT on Chipmunk2D. Links the physics library and, for the replay check on the real
# replay, the data readers -- nothing else of pcid.
add_executable(physics_test physics_test.cc replay_test.cc ../test_util.cc)
target_link_libraries(physics_test PRIVATE pcid_physics pcid_data PkgConfig::BLOSC GTest::gtest_main
                                           pcid_warnings)
target_compile_definitions(physics_test PRIVATE PCID_TEST_DATA_DIR="${PCID_TEST_DATA_DIR}"
                                                PCID_PYTHON="${PCID_TEST_PYTHON}")
gtest_discover_tests(physics_test DISCOVERY_TIMEOUT 60)
