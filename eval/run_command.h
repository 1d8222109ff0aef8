// `pcid run`: everything between a parsed configuration and a complete run in the database.
#pragma once

#include <cstdint>
#include <iosfwd>

#include "eval/config.h"

namespace pcid::eval {

// The default configuration: configs/pusht.toml as built into the binary.
const char* DefaultConfigText();
Config DefaultConfig();

// Loads the data the config names (or simulates it), begins a run in config.db, writes it and
// marks it complete; on any error marks the run failed with the message and rethrows. Progress
// goes to `log`. Returns the run id.
std::int64_t ExecuteRun(const Config& config, std::ostream& log);

// Prints pooled AUC and AP per channel of a run, read back from the database.
void PrintPooledTable(const std::string& db_path, std::int64_t run_id, std::ostream& out);

}  // namespace pcid::eval
