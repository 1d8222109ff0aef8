add_library(pcid_db database.cc dump.cc heartbeat.cc merge.cc npz.cc proposals.cc queries.cc replay_store.cc results_store.cc score_column.cc
                   run_lifecycle.cc schema.cc vocabulary.cc)
target_include_directories(pcid_db PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pcid_db PUBLIC SQLite::SQLite3 Threads::Threads PRIVATE Boost::headers ZLIB::ZLIB
                                                                         pcid_warnings)
