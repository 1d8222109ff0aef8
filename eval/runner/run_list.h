// Many runs: a list of runs, built by `pcid run --seeds`, `pcid replicate` or a sweep file, and
// the executors that carry a list out. Every executor gives each run the rows a single
// `pcid run` of its config gives (runs are independent; each fits with its own threads).
//
//   builders                                executors
//   SeedRuns            pcid run --seeds        ExecuteInThreads  this process, kRunsAtATime at
//   once RunReplicationStudy pcid replicate          RunSweepLocal     one process per run
//   (sweep_tasks.h) LoadSweep           sweep files             SubmitSweep       a Slurm job array
//   (sweep_tasks.h)
//
// The process and Slurm executors run a list written out as a sweep directory, one config and
// one SQLite shard per run, so any run can be retried alone; the thread executor writes into the
// runs' own databases directly.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "eval/config/config.h"

namespace pcid::eval {

// How many runs ExecuteInThreads makes at once (each fits with one thread): on the two-core
// machines pcid is tuned for, two single-threaded runs beat one run on two threads.
inline constexpr int kRunsAtATime = 2;

struct PlannedRun {
  std::string name;  // how progress lines name the run ("seed 3", "text seed 0")
  Config config;     // its effective config (config.db is where its rows go)
};
using RunList = std::vector<PlannedRun>;

// One run of `config` per seed, in order, each named "seed S", models beside the database.
RunList SeedRuns(const Config& config, const std::vector<std::uint64_t>& seeds);

// Makes every run of `runs` in this process, min(kRunsAtATime, first config's num_threads) at a
// time, each with num_threads = 1 so that its rows are those a single run gives. Progress lines
// carry the run's name. Returns the run ids in list order (ids are assigned as runs begin). On a
// failure, runs already going finish, later ones are not started, and the first error is
// rethrown.
std::vector<std::int64_t> ExecuteInThreads(const RunList& runs, std::ostream& log);

}  // namespace pcid::eval
