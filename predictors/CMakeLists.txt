add_library(pcid_predictors INTERFACE)
target_include_directories(pcid_predictors INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(pcid_predictors INTERFACE Eigen3::Eigen)
