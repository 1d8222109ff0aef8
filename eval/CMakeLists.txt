# configs/pusht.toml is compiled into the binary as the default configuration.
file(READ ${PROJECT_SOURCE_DIR}/configs/pusht.toml PCID_DEFAULT_CONFIG_TOML)
configure_file(default_config.h.in ${CMAKE_CURRENT_BINARY_DIR}/eval/default_config.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/pusht.toml)
configure_file(pcid_version.h.in ${CMAKE_CURRENT_BINARY_DIR}/pcid_version.h @ONLY)

add_library(pcid_eval
  channels.cc config.cc dataset.cc empirical.cc interrupt.cc models.cc monitor.cc perturb.cc protocol.cc rollout.cc
  uncertainty.cc
  run_command.cc sha256.cc simulator.cc standardize.cc training.cc window.cc zarr.cc)
target_include_directories(pcid_eval PUBLIC ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(pcid_eval
  PUBLIC pcid_stats pcid_db pcid_predictors Eigen3::Eigen tomlplusplus::tomlplusplus
         nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE pcid_warnings PkgConfig::BLOSC)

add_executable(pcid pcid_main.cc)
target_link_libraries(pcid PRIVATE pcid_eval pcid_reports Boost::program_options pcid_warnings)
