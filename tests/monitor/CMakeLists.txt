# Monitor: channels, model files, online scoring, the empirical scores, c_limit and d_consist.
# Links pcid_monitor (with the predictor models and the physics below it); no protocol.
pcid_test(monitor_test SOURCES monitor_test.cc LIBS pcid_monitor pcid_test_util
                                                    nlohmann_json::nlohmann_json)
pcid_test(empirical_test SOURCES empirical_test.cc LIBS pcid_monitor)
pcid_test(audit_test SOURCES audit_test.cc LIBS pcid_monitor)
