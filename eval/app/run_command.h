// `pcid run` and `pcid runs`: everything between a parsed configuration and a complete run in the
// database, resuming a run that died, and telling live runs from dead ones.
#pragma once

#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "eval/app/config.h"
#include "eval/data/dataset.h"

namespace pcid::eval {

// The default configuration: configs/pusht.toml as built into the binary.
const char* DefaultConfigText();
Config DefaultConfig();

// The data the config names (or the simulator's), with episodes shorter than one window dropped.
Dataset LoadRunData(const Config& config);

// Where a run's model set goes: config.model_out, or <db without .sqlite>.run<ID>.model.json.
std::string ModelPath(const Config& config, std::int64_t run_id);

// Loads the data the config names (or simulates it), begins a run in config.db, writes it and
// marks it complete; on any error marks the run failed with the message and rethrows. Progress
// goes to `log`. Returns the run id.
std::int64_t ExecuteRun(const Config& config, std::ostream& log);

// Continues run `run_id` of `db_path` that died (killed, interrupted, machine lost) from its last
// completed stage, with the configuration stored in the run; networks already stored are not
// refitted and the rows are those an uninterrupted run gives. Refuses a complete run, a run
// that is still alive, and data whose fingerprint changed since the run began.
void ResumeRun(const std::string& db_path, std::int64_t run_id, std::ostream& log);

// Runs seeds first..last with the same config into config.db, two runs at a time (each with
// num_threads = 1, so every run's rows are those a single run with that seed gives). Progress
// lines carry the seed. Returns the run ids in seed order (ids are assigned as runs begin, so
// they need not increase with the seed). On a failure, runs already going finish, later seeds are
// not started, and the first error is rethrown.
std::vector<std::int64_t> ExecuteSeedRuns(const Config& config, std::uint64_t first,
                                          std::uint64_t last, std::ostream& log);

// Runs every config (each into its own config.db, which may be the same file), two at a time,
// each with num_threads = 1 so that its rows are those a single run gives. Progress lines carry
// `names[i]`. Returns the run ids in config order. On a failure, runs already going finish, later
// ones are not started, and the first error is rethrown.
std::vector<std::int64_t> ExecuteRuns(const std::vector<Config>& configs,
                                      const std::vector<std::string>& names, std::ostream& log);

// Prints pooled AUC and AP per channel of a run, read back from the database.
void PrintPooledTable(const std::string& db_path, std::int64_t run_id, std::ostream& out);

// Whether a run marked 'running' is alive: its process exists on this host, or (another host)
// its heartbeat is recent. Empty for a live run (or one not running), else why it is not.
std::string StaleReason(const std::string& status, const std::string& host, std::int64_t pid,
                        const std::string& heartbeat_at, std::chrono::seconds stale_after);

// `pcid runs`: every run with status, protocol, seed, label, data and duration; running runs are
// shown as alive, dead or stale. With mark_stale, dead and stale runs are marked failed with the
// reason. Returns the number of runs marked.
int ListRuns(const std::string& db_path, bool mark_stale, std::chrono::seconds stale_after,
             std::ostream& out);

}  // namespace pcid::eval
