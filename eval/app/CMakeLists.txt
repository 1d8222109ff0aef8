# App: the TOML config and the pcid command line; parse and dispatch only.
# configs/pusht.toml is compiled into the binary as the default configuration.
file(READ ${PROJECT_SOURCE_DIR}/configs/pusht.toml PCID_DEFAULT_CONFIG_TOML)
configure_file(default_config.h.in ${CMAKE_CURRENT_BINARY_DIR}/eval/app/default_config.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/pusht.toml)

add_library(pcid_app config.cc replicate.cc run_command.cc sweep.cc sweep_tasks.cc)
target_include_directories(pcid_app PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(pcid_app PUBLIC pcid_protocol PRIVATE tomlplusplus::tomlplusplus
                               pcid_warnings)

add_executable(pcid pcid_main.cc)
target_link_libraries(pcid PRIVATE pcid_app pcid_reports Boost::program_options pcid_warnings)
# The binary stays at build/eval/pcid, where the README and scripts expect it.
set_target_properties(pcid PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/eval)
