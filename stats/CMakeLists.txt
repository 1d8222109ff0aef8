add_library(pcid_stats metrics.cc)
target_include_directories(pcid_stats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pcid_stats PRIVATE pcid_warnings)
