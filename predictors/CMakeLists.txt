add_library(pcid_predictors fit.cc mlp.cc mlp_cost.cc plant_fit.cc)
target_include_directories(pcid_predictors PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pcid_predictors PUBLIC Eigen3::Eigen Ceres::ceres pcid_stats
                                      PRIVATE pcid_warnings)
