// A run's lifecycle: everything between a parsed configuration and a complete run in the
// database -- loading the data, executing, resuming a run that died, where its models go, and
// telling live runs from dead ones. Many runs at once: eval/runner/run_list.h.
#pragma once

#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "db/queries.h"
#include "eval/closed_loop/policy.h"
#include "eval/config/config.h"
#include "eval/data/dataset.h"
#include "eval/runner/import_scores.h"

namespace pcid::eval {

// The data the config names (or the simulator's), with episodes shorter than one window dropped,
// each episode repeated data.repeat times with fresh noise (RepeatEpisodes, the run seed).
Dataset LoadRunData(const Config& config);

// Where a run's model set goes: config.model_out, or <db without .sqlite>.run<ID>.model.json.
std::string ModelPath(const Config& config, std::int64_t run_id);

// Monitors a run computes beyond its config's channels: functions called on every scored
// proposal after the built-in stages and evaluated as imported channels are
// (eval/runner/import_scores.h), before the run is marked complete. They are not part of the
// stored config: a resumed run (ResumeRun) does not call them again.
struct ExtraChannels {
  std::vector<FunctionChannel> channels;
  std::size_t batch_size = kDefaultChannelBatch;  // windows per call
  // The closed-loop stage's policy in place of the nearest-chunk one (e.g. a Python callable's;
  // null: the nearest-chunk policy). Likewise not stored: a resumed run uses the nearest-chunk
  // policy.
  std::shared_ptr<const ProposingPolicy> closed_loop_policy;
};

// Episodes a caller holds in memory (Python's pcid.run(episodes=...)), run in place of the data
// the config names: read as a data file's are (EpisodesDataset), recorded with `source` as the
// run's data_source and their fingerprint. A resumed run cannot read them again: ResumeRun
// refuses it, as for any data whose fingerprint changed.
struct InMemoryData {
  std::vector<Episode> episodes;
  std::string source = "python:episodes";
};

// Loads the data the config names (or simulates it, or takes `data`), begins a run in
// config.db, writes it (and the extra channels) and marks it complete; on any error marks the run
// failed with the message and rethrows. A malformed or clashing extra channel name is refused
// before the run begins. Progress goes to `log`. Returns the run id.
std::int64_t ExecuteRun(const Config& config, std::ostream& log, const ExtraChannels& extra = {},
                        const InMemoryData* data = nullptr);

// Continues run `run_id` of `db_path` that died (killed, interrupted, machine lost) from its last
// completed stage, with the configuration stored in the run; networks already stored are not
// refitted and the rows are those an uninterrupted run gives. Refuses a complete run, a run
// that is still alive, and data whose fingerprint changed since the run began.
void ResumeRun(const std::string& db_path, std::int64_t run_id, std::ostream& log);

// How old another host's heartbeat may be before its run counts as dead (`pcid runs
// --stale-after` overrides it). The heartbeat is written every few seconds (db/heartbeat.h).
inline constexpr std::chrono::seconds kStaleAfter{120};

// Whether a run marked 'running' is alive: its process exists on this host, or (another host)
// its heartbeat is recent. Empty for a live run (or one not running), else why it is not.
std::string StaleReason(const std::string& status, const std::string& host, std::int64_t pid,
                        const std::string& heartbeat_at, std::chrono::seconds stale_after);

// A run of a database as `pcid runs` shows it: its row, its status with liveness ("running
// (alive)", "running (stale: ...)", "failed (marked stale: ...)") and its duration in seconds
// (-1 when unknown).
struct RunState {
  db::RunRow row;
  std::string status;
  std::int64_t seconds = -1;
  bool marked_stale = false;  // marked failed by this call
};

// Every run of `db_path` with its state. With mark_stale, each run marked 'running' whose
// process is gone (StaleReason) is marked failed with the reason.
std::vector<RunState> RunStates(const std::string& db_path, bool mark_stale,
                                std::chrono::seconds stale_after);

// A UTC timestamp as the database writes it ("2026-12-19T17:45:20Z") in seconds since the
// epoch, or -1 when `text` is not one.
std::int64_t UtcSeconds(const std::string& text);

}  // namespace pcid::eval
