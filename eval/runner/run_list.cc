#include "eval/runner/run_list.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <ostream>
#include <sstream>

#include "db/results_store.h"
#include "eval/runner/run_lifecycle.h"
#include "stats/parallel.h"

namespace pcid::eval {

RunList SeedRuns(const Config& config, const std::vector<std::uint64_t>& seeds) {
  RunList out;
  for (std::uint64_t seed : seeds) {
    Config c = config;
    c.seed = seed;
    c.model_out = "";
    out.push_back(
        {"seed " + std::to_string(seed), c, {{"seed", std::to_string(seed)}}, "the run's config"});
  }
  return out;
}

std::vector<std::int64_t> ExecuteInThreads(const RunList& runs, std::ostream& log) {
  std::vector<std::int64_t> ids(runs.size(), 0);
  std::mutex log_mutex;
  const auto say = [&](const std::string& text) {
    std::lock_guard<std::mutex> lock(log_mutex);
    log << "pcid: " << text << std::flush;
  };
  for (const PlannedRun& r : runs) db::ResultsStore create(r.config.db);  // schemas first
  const int at_once =
      runs.empty() ? 1 : std::min(kRunsAtATime, std::max(1, runs.front().config.num_threads));
  stats::ParallelFor(static_cast<std::int64_t>(runs.size()), at_once, [&](std::int64_t i) {
    const PlannedRun& run = runs[static_cast<std::size_t>(i)];
    Config c = run.config;
    c.num_threads = 1;
    const auto t0 = std::chrono::steady_clock::now();
    say(run.name + " started\n");
    std::ostringstream run_log;
    try {
      ids[static_cast<std::size_t>(i)] = ExecuteRun(c, run_log);
    } catch (const std::exception& e) {
      say(run.name + " failed: " + e.what() + "\n");
      throw;
    }
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    char buf[64];
    std::snprintf(buf, sizeof buf, " (%.1f s)\n", secs);
    std::ostringstream line;
    line << run.name << " complete as run " << ids[static_cast<std::size_t>(i)] << buf;
    say(line.str());
  });
  return ids;
}

}  // namespace pcid::eval
