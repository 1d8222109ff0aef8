// `pcid run`: everything between a parsed configuration and a complete run in the database.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <vector>

#include "eval/config.h"

namespace pcid::eval {

// The default configuration: configs/pusht.toml as built into the binary.
const char* DefaultConfigText();
Config DefaultConfig();

// Loads the data the config names (or simulates it), begins a run in config.db, writes it and
// marks it complete; on any error marks the run failed with the message and rethrows. Progress
// goes to `log`. Returns the run id.
std::int64_t ExecuteRun(const Config& config, std::ostream& log);

// Runs seeds first..last with the same config into config.db, two runs at a time (each with
// num_threads = 1, so every run's rows are those a single run with that seed gives). Progress
// lines carry the seed. Returns the run ids in seed order (ids are assigned as runs begin, so
// they need not increase with the seed). On a failure, runs already going finish, later seeds are
// not started, and the first error is rethrown.
std::vector<std::int64_t> ExecuteSeedRuns(const Config& config, std::uint64_t first,
                                          std::uint64_t last, std::ostream& log);

// Prints pooled AUC and AP per channel of a run, read back from the database.
void PrintPooledTable(const std::string& db_path, std::int64_t run_id, std::ostream& out);

}  // namespace pcid::eval
