# CLI: one file per subcommand, each parsing its options and calling the runner or the reports.
# common.cc holds the command table, the one place a subcommand is registered. pcid_cli is linked
# by the pcid executable only.
add_library(pcid_cli common.cc compare.cc dump.cc export.cc import_scores.cc merge.cc replay.cc replicate.cc report.cc run.cc
                     runs.cc score.cc sweep.cc)
target_include_directories(pcid_cli PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${PROJECT_BINARY_DIR}/eval)
target_link_libraries(pcid_cli PUBLIC pcid_runner pcid_reports Boost::program_options
                               PRIVATE pcid_warnings)

add_executable(pcid main.cc)
target_include_directories(pcid PRIVATE ${PROJECT_BINARY_DIR}/eval)
target_link_libraries(pcid PRIVATE pcid_cli pcid_warnings)
# The binary stays at build/eval/pcid, where the README and scripts expect it.
set_target_properties(pcid PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/eval)
