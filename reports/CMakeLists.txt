# Report generators: read only the results database.
add_library(pcid_reports closed_loop.cc compare.cc figures.cc render.cc replication.cc report.cc
                         table_pictures.cc)
target_include_directories(pcid_reports PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pcid_reports PUBLIC pcid_db pcid_stats PRIVATE pcid_warnings)
