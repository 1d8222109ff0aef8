# Config: the run configuration as TOML -- defaults (configs/pusht.toml, compiled in), parsing,
# validation by the option structs' IsValid, one override function over dotted keys, and the
# small grammars (seed lists, task lists, overrides) every input shares.
file(READ ${PROJECT_SOURCE_DIR}/configs/pusht.toml PCID_DEFAULT_CONFIG_TOML)
configure_file(default_config.h.in ${PROJECT_BINARY_DIR}/eval/config/default_config.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/pusht.toml)

add_library(pcid_config config.cc grammar.cc toml_grammar.cc)
target_include_directories(pcid_config PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${PROJECT_BINARY_DIR})
target_link_libraries(pcid_config PUBLIC pcid_protocol tomlplusplus::tomlplusplus PRIVATE
                                  pcid_warnings)
