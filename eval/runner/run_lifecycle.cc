#include "eval/runner/run_lifecycle.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <mutex>
#include <ostream>
#include <set>
#include <sstream>
#include <vector>

#include "db/heartbeat.h"
#include "db/queries.h"
#include "db/results_store.h"
#include "db/run_lifecycle.h"
#include "db/schema.h"
#include "db/vocabulary.h"
#include "eval/data/simulator.h"
#include "eval/protocol/run.h"
#include "eval/protocol/training.h"
#include "eval/runner/progress.h"
#include "pcid_version.h"

namespace pcid::eval {
namespace {

// Writes every stage of an open run under a heartbeat and marks it complete, or failed with the
// message (and rethrows).
void WriteAndFinish(const Config& config, const Dataset& data, db::ResultsStore& store,
                    std::int64_t run_id, std::ostream& log, const ExtraChannels& extra) {
  try {
    const db::Heartbeat heartbeat(config.db, run_id);
    const bool tty = IsTerminal(log);
    const std::unique_ptr<FitProgress> board = MakeFitBoard(log, tty);
    const RunIo io{store,
                   run_id,
                   StageProgress(log, tty),
                   board.get(),
                   ModelPath(config, run_id),
                   extra.closed_loop_policy.get()};
    const RunSummary summary = WriteRun(config, data, io);
    log << "  models saved to " << summary.model_path << "\n";
    ScoreFunctionChannels(store, run_id, config, extra.channels, extra.batch_size, log);
    db::FinishRun(store, run_id, true);
  } catch (const std::exception& e) {
    try {
      db::FinishRun(store, run_id, false, e.what());
    } catch (...) {
    }
    throw;
  }
}

// Names well formed, none of pcid's and none twice; a function to call; a batch of >= 1.
void CheckExtraChannels(const ExtraChannels& extra) {
  if (extra.batch_size == 0) throw std::invalid_argument("channel batch size: must be at least 1");
  std::set<std::string> seen;
  for (const FunctionChannel& f : extra.channels) {
    CheckChannelName(f.name);
    if (!seen.insert(f.name).second) throw ImportError("channel name '" + f.name + "' given twice");
    if (!f.score) throw std::invalid_argument("channel " + f.name + ": no function to call");
  }
}

void DescribeData(const Dataset& data, std::int64_t min_frames, double seconds, std::ostream& log) {
  char took[32];
  std::snprintf(took, sizeof took, "%.3f", seconds);
  log << "  data: " << data.source << ": " << data.episodes.size() << " episodes kept, "
      << data.episodes_dropped_short << " dropped as shorter than " << min_frames << " frames, "
      << data.frames_read << " frames read in " << took << " s (d_z = " << data.state_dim
      << ", d_a = " << data.command_dim << ")\n";
  if (!data.pictures_not_read.empty())
    log << "  data: not read: " << data.pictures_not_read << "\n";
}

// LoadRunData (or the episodes in memory), and the wall time it took in `seconds`.
Dataset TimedLoad(const Config& config, const InMemoryData* in_memory, double& seconds) {
  const auto start = std::chrono::steady_clock::now();
  Dataset data;
  if (in_memory) {
    LoadOptions load = config.load;
    load.min_frames = config.protocol.horizon + 1;
    data = EpisodesDataset(in_memory->episodes, load, in_memory->source);
    RepeatEpisodes(data, load, config.seed);
  } else {
    data = LoadRunData(config);
  }
  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return data;
}

}  // namespace

std::int64_t UtcSeconds(const std::string& text) {
  std::tm tm{};
  if (!strptime(text.c_str(), "%Y-%m-%dT%H:%M:%SZ", &tm)) return -1;
  return static_cast<std::int64_t>(timegm(&tm));
}

Dataset LoadRunData(const Config& config) {
  LoadOptions load = config.load;
  load.min_frames = config.protocol.horizon + 1;
  Dataset data = config.data.empty()
                     ? SimulateDataset(config.simulator, config.simulator_seed, load)
                     : LoadDataset(config.data, load);
  RepeatEpisodes(data, load, config.seed);
  return data;
}

std::string ModelPath(const Config& config, std::int64_t run_id) {
  if (!config.model_out.empty()) return config.model_out;
  std::string base = config.db;
  const std::string ext = ".sqlite";
  if (base.size() > ext.size() && base.compare(base.size() - ext.size(), ext.size(), ext) == 0) {
    base.resize(base.size() - ext.size());
  }
  return base + ".run" + std::to_string(run_id) + ".model.json";
}

std::int64_t ExecuteRun(const Config& config, std::ostream& log, const ExtraChannels& extra,
                        const InMemoryData* in_memory) {
  CheckExtraChannels(extra);
  db::ResultsStore store(config.db);
  db::RunInfo info;
  info.protocol = config.protocol.name;
  info.seed = static_cast<std::int64_t>(config.seed);
  info.config = ToToml(config);
  info.data_source = in_memory             ? in_memory->source
                     : config.data.empty() ? "simulator"
                                           : config.data;
  info.code_version = kPcidCodeVersion;
  info.label = config.label;
  const std::int64_t run_id = db::BeginRun(store, info);
  log << "pcid: run " << run_id << " started (" << config.protocol.name << " protocol, seed "
      << config.seed << ", database " << config.db << ")\n";
  Dataset data;
  double read_seconds = 0;
  try {
    data = TimedLoad(config, in_memory, read_seconds);
  } catch (const std::exception& e) {
    db::FinishRun(store, run_id, false, e.what());
    throw;
  }
  DescribeData(data, config.protocol.horizon + 1, read_seconds, log);
  db::SetRunData(store, run_id, data.source, data.sha256);
  WriteAndFinish(config, data, store, run_id, log, extra);
  return run_id;
}

void ResumeRun(const std::string& db_path, std::int64_t run_id, std::ostream& log) {
  db::ResultsStore store(db_path);
  const std::optional<db::RunRow> run = store.Run(run_id);
  if (!run) throw std::runtime_error(db_path + ": no run " + std::to_string(run_id));
  if (run->status == db::status::kComplete) {
    throw std::runtime_error(db_path + ": run " + std::to_string(run_id) + " is already complete");
  }
  if (run->status == db::status::kRunning &&
      StaleReason(run->status, run->host, run->pid, run->heartbeat_at, kStaleAfter).empty()) {
    throw std::runtime_error(db_path + ": run " + std::to_string(run_id) +
                             " is still running (process " + std::to_string(run->pid) + " on " +
                             run->host + "); resume it only once it has died");
  }
  Config config = ParseConfig(run->config, db_path + ": run " + std::to_string(run_id) + " config");
  config.db = db_path;
  double read_seconds = 0;
  const Dataset data = TimedLoad(config, nullptr, read_seconds);
  if (data.sha256 != run->data_sha256) {
    throw std::runtime_error(db_path + ": run " + std::to_string(run_id) + " read data " +
                             run->data_source + " with SHA-256 " + run->data_sha256 +
                             "; it now reads " + data.sha256 + ": the data changed, not resuming");
  }
  const std::set<std::string> done = db::Stages(store, run_id);
  log << "pcid: resuming run " << run_id << " (" << done.size() << " of " << db::kStages.size()
      << " stages done, " << store.FittedModels(run_id).size() << " networks stored)\n";
  DescribeData(data, config.protocol.horizon + 1, read_seconds, log);
  db::ReopenRun(store, run_id);
  WriteAndFinish(config, data, store, run_id, log, ExtraChannels{});
}

std::string StaleReason(const std::string& status, const std::string& host, std::int64_t pid,
                        const std::string& heartbeat_at, std::chrono::seconds stale_after) {
  if (status != db::status::kRunning) return "";
  if (host == db::HostName()) {
    if (pid > 0 && (kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM)) return "";
    return "process " + std::to_string(pid) + " on " + host + " is gone";
  }
  const std::int64_t last = UtcSeconds(heartbeat_at);
  const std::int64_t age = static_cast<std::int64_t>(std::time(nullptr)) - last;
  if (last >= 0 && age <= stale_after.count()) return "";
  return "no heartbeat from " + host + " since " +
         (heartbeat_at.empty() ? std::string("the start") : heartbeat_at);
}

std::vector<RunState> RunStates(const std::string& db_path, bool mark_stale,
                                std::chrono::seconds stale_after) {
  db::ResultsStore store(db_path);
  std::vector<RunState> out;
  for (const db::RunRow& r : db::ListRuns(store)) {
    RunState state{r, r.status, -1, false};
    const std::string stale = StaleReason(r.status, r.host, r.pid, r.heartbeat_at, stale_after);
    if (r.status == db::status::kRunning) {
      state.status = stale.empty() ? "running (alive)" : "running (stale: " + stale + ")";
    }
    if (!stale.empty() && mark_stale) {
      db::FinishRun(store, r.run_id, false, "stale: " + stale);
      state.status = "failed (marked stale: " + stale + ")";
      state.marked_stale = true;
    }
    const std::int64_t begin = UtcSeconds(r.started_at);
    const std::int64_t end =
        r.finished_at.empty() ? UtcSeconds(r.heartbeat_at) : UtcSeconds(r.finished_at);
    if (begin >= 0 && end >= begin) state.seconds = end - begin;
    out.push_back(std::move(state));
  }
  return out;
}

}  // namespace pcid::eval
