# Predictor models (MLPs and the PD plant law): Eigen only, for the online monitor.
add_library(pcid_models activation.cc activation_sse2.cc activation_avx2.cc causal_mlp.cc mlp.cc)
set_source_files_properties(activation_avx2.cc PROPERTIES COMPILE_OPTIONS -mavx2)
target_include_directories(pcid_models PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pcid_models PUBLIC Eigen3::Eigen PRIVATE pcid_warnings)

# Their fits: Ceres cost functions and solvers.
add_library(pcid_predictors causal_fit.cc fit.cc mlp_cost.cc mlp_float.cc plant_fit.cc)
target_include_directories(pcid_predictors PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pcid_predictors PUBLIC pcid_models Eigen3::Eigen Ceres::ceres pcid_stats
                                      PRIVATE pcid_warnings)
