# Predictor models and their fits. selective_predict_test needs the models only (no Ceres).
pcid_test(predictors_test SOURCES predictors_test.cc LIBS pcid_predictors)
pcid_test(float_fit_test SOURCES float_fit_test.cc LIBS pcid_predictors)
# The horizon-causal structure (causal_nets.h is shared with tests/monitor/audit_test.cc).
pcid_test(causal_test SOURCES causal_test.cc LIBS pcid_predictors)
# Selected outputs of a network against full calls, bit for bit.
pcid_test(selective_predict_test SOURCES selective_predict_test.cc LIBS pcid_models)
# Conditional flow matching: the straight path's pairs, a bimodal fit, thread independence.
pcid_test(flow_matching_test SOURCES flow_matching_test.cc LIBS pcid_predictors)
# pcid's Levenberg-Marquardt and the networks' products: the Gram and GEMM kernels, the blocked
# normal equations, ceres::Solve beside.
pcid_test(levenberg_marquardt_test SOURCES levenberg_marquardt_test.cc LIBS pcid_predictors)
