// The run configuration as a TOML file. `configs/pusht.toml` spells out every key with the
// paper's values; a key not given takes the default of the option structs (the same values).
// One table of keys (ConfigKeys) drives parsing, writing and the unknown-key check; values are
// validated by the option structs' own IsValid. Errors (ConfigError) name the file and the key.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "eval/data/dataset.h"
#include "eval/data/simulator.h"
#include "eval/protocol/options.h"

namespace pcid::eval {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The protocol's options, plus where the data come from and where results go.
struct Config : RunOptions {
  std::string db = "results.sqlite";
  std::string data;  // empty: the embedded simulator; else a .zarr directory, .csv or .hdf5 file
  LoadOptions load;  // [data] keys other than path
  std::uint64_t simulator_seed = 0;
  SimulatorOptions simulator;
  std::string model_out;  // where to save the fitted models ("" = beside the db)
  std::string label;      // a free-form run label stored in runs.label

  bool operator==(const Config&) const = default;
};

// The default configuration: configs/pusht.toml as built into the library.
const char* DefaultConfigText();
Config DefaultConfig();

// "section.key" of every key, in the order ToToml writes them.
std::vector<std::string> ConfigKeys();

// Parses TOML text; `where` names the source in errors. Validates the result.
Config ParseConfig(const std::string& toml_text, const std::string& where);
Config LoadConfigFile(const std::string& path);
// Every option struct's IsValid; throws ConfigError naming `where` and the key.
void ValidateConfig(const Config& config, const std::string& where);
// The effective configuration as TOML; ParseConfig(ToToml(c)) == c for every valid c.
std::string ToToml(const Config& config);

// `base` with some keys set: each override is a dotted key ("seed", "protocol.rho") and its value
// as TOML text ("3", "[1.0, 2.0]", "\"concatenated\""). Every key and value is checked as in a
// file (ConfigError naming `where` and the key).
using ConfigOverrides = std::vector<std::pair<std::string, std::string>>;
Config ApplyOverrides(const Config& base, const ConfigOverrides& overrides,
                      const std::string& where);

}  // namespace pcid::eval
