add_library(pcid_stats bootstrap.cc conformal.cc intervals.cc metrics.cc standardization.cc summary.cc)
target_include_directories(pcid_stats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pcid_stats PUBLIC Threads::Threads PRIVATE pcid_warnings Boost::boost)
