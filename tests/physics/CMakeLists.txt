# Physics: PushT on Chipmunk2D. Links the physics library and, for the replay check on the real
# replay, the data readers (a lower layer) -- nothing else of pcid.
pcid_test(physics_test SOURCES physics_test.cc replay_test.cc LIBS pcid_physics pcid_data
                                                                   pcid_test_util)
target_compile_definitions(physics_test PRIVATE PCID_PYTHON="${PCID_TEST_PYTHON}")
