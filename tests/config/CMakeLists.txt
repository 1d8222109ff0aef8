# Config: defaults, parsing, validation and round trips of the TOML run configuration.
pcid_test(config_test SOURCES config_test.cc LIBS pcid_config)
