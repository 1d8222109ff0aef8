add_library(pcid_db database.cc dump.cc queries.cc results_store.cc)
target_include_directories(pcid_db PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pcid_db PUBLIC SQLite::SQLite3 PRIVATE pcid_warnings)
