#include "eval/app/run_command.h"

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
#include "db/schema.h"
#include "eval/app/default_config.h"
#include "eval/data/simulator.h"
#include "eval/protocol/parallel.h"
#include "eval/protocol/run.h"
#include "eval/protocol/training.h"
#include "pcid_version.h"

namespace pcid::eval {
namespace {

// Fit progress: on a terminal, one line per fit updated in place (cursor movement); otherwise a
// plain line when each fit finishes.
class FitBoard : public FitProgress {
 public:
  FitBoard(std::ostream& out, bool tty) : out_(out), tty_(tty) {}
  void Start(int slot, const std::string& name) override {
    std::lock_guard<std::mutex> lock(mu_);
    if (static_cast<int>(names_.size()) <= slot) {
      names_.resize(static_cast<std::size_t>(slot) + 1);
      row_.resize(static_cast<std::size_t>(slot) + 1, -1);
    }
    names_[static_cast<std::size_t>(slot)] = name;
    if (tty_) {
      row_[static_cast<std::size_t>(slot)] = lines_++;
      out_ << "  fit " << name << ": starting\n" << std::flush;
    }
  }
  void Iteration(int slot, int iteration, double cost) override {
    if (!tty_) return;
    std::lock_guard<std::mutex> lock(mu_);
    char buf[160];
    std::snprintf(buf, sizeof buf, "  fit %s: iteration %d, cost %.6g",
                  names_[static_cast<std::size_t>(slot)].c_str(), iteration, cost);
    Rewrite(slot, buf);
  }
  void Finish(int slot, const FitRecord& r) override {
    std::lock_guard<std::mutex> lock(mu_);
    char buf[200];
    std::snprintf(buf, sizeof buf, "  fit %s: %s, %d iterations, cost %.6g -> %.6g, %.1f s",
                  names_[static_cast<std::size_t>(slot)].c_str(), r.summary.termination.c_str(),
                  r.summary.iterations, r.summary.initial_cost, r.summary.final_cost,
                  r.summary.seconds);
    if (tty_) {
      Rewrite(slot, buf);
    } else {
      out_ << buf << "\n" << std::flush;
    }
  }

 private:
  void Rewrite(int slot, const char* text) {
    const int up = lines_ - row_[static_cast<std::size_t>(slot)];
    out_ << "\033[" << up << "A\r\033[2K" << text << "\033[" << up << "B\r" << std::flush;
  }
  std::ostream& out_;
  bool tty_;
  std::mutex mu_;
  std::vector<std::string> names_;
  std::vector<int> row_;
  int lines_ = 0;
};

// Progress lines: on a terminal one line per stage updated in place; otherwise a line when each
// stage is done.
ProgressFn StageProgress(std::ostream& log, bool tty) {
  const auto t0 = std::chrono::steady_clock::now();
  return [&log, tty, t0](const std::string& stage, std::int64_t done, std::int64_t total) {
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    char buf[160];
    if (tty) {
      std::snprintf(buf, sizeof buf, "\r  %s: %lld/%lld  (%.1f s)%s", stage.c_str(),
                    static_cast<long long>(done), static_cast<long long>(total), secs,
                    done == total ? "\n" : "");
      log << buf << std::flush;
    } else if (done == total) {
      std::snprintf(buf, sizeof buf, "  %s: done (%.1f s)\n", stage.c_str(), secs);
      log << buf << std::flush;
    }
  };
}

bool IsTerminal(const std::ostream& log) { return isatty(fileno(stderr)) && &log == &std::clog; }

// Writes every stage of an open run under a heartbeat and marks it complete, or failed with the
// message (and rethrows).
void WriteAndFinish(const Config& config, const Dataset& data, db::ResultsStore& store,
                    std::int64_t run_id, std::ostream& log) {
  try {
    const db::Heartbeat heartbeat(config.db, run_id);
    const bool tty = IsTerminal(log);
    FitBoard board(log, tty);
    const RunIo io{store, run_id, StageProgress(log, tty), &board, ModelPath(config, run_id)};
    const RunSummary summary = WriteRun(config, data, io);
    log << "  models saved to " << summary.model_path << "\n";
    store.FinishRun(run_id, true);
  } catch (const std::exception& e) {
    try {
      store.FinishRun(run_id, false, e.what());
    } catch (...) {
    }
    throw;
  }
}

void DescribeData(const Dataset& data, std::int64_t min_frames, std::ostream& log) {
  log << "  data: " << data.source << ": " << data.episodes.size() << " episodes kept, "
      << data.episodes_dropped_short << " dropped as shorter than " << min_frames << " frames, "
      << data.frames_read << " frames read (d_z = " << data.state_dim
      << ", d_a = " << data.command_dim << ")\n";
}

// The last heartbeat as seconds since the epoch, or -1.
std::int64_t ParseUtc(const std::string& text) {
  std::tm tm{};
  if (!strptime(text.c_str(), "%Y-%m-%dT%H:%M:%SZ", &tm)) return -1;
  return static_cast<std::int64_t>(timegm(&tm));
}

}  // namespace

const char* DefaultConfigText() { return kDefaultConfigToml; }

Config DefaultConfig() { return ParseConfig(kDefaultConfigToml, "configs/pusht.toml (built in)"); }

Dataset LoadRunData(const Config& config) {
  LoadOptions load = config.load;
  load.min_frames = config.protocol.horizon + 1;
  if (config.data.empty()) return SimulateDataset(config.simulator, config.simulator_seed, load);
  return LoadDataset(config.data, load);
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

std::int64_t ExecuteRun(const Config& config, std::ostream& log) {
  db::ResultsStore store(config.db);
  db::RunInfo info;
  info.protocol = config.protocol.name;
  info.seed = static_cast<std::int64_t>(config.seed);
  info.config = ToToml(config);
  info.data_source = config.data.empty() ? "simulator" : config.data;
  info.code_version = kPcidCodeVersion;
  info.label = config.label;
  const std::int64_t run_id = store.BeginRun(info);
  log << "pcid: run " << run_id << " started (" << config.protocol.name << " protocol, seed "
      << config.seed << ", database " << config.db << ")\n";
  Dataset data;
  try {
    data = LoadRunData(config);
  } catch (const std::exception& e) {
    store.FinishRun(run_id, false, e.what());
    throw;
  }
  DescribeData(data, config.protocol.horizon + 1, log);
  db::SetRunData(store.db(), run_id, data.source, data.sha256);
  WriteAndFinish(config, data, store, run_id, log);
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
      StaleReason(run->status, run->host, run->pid, run->heartbeat_at, std::chrono::seconds(120))
          .empty()) {
    throw std::runtime_error(db_path + ": run " + std::to_string(run_id) +
                             " is still running (process " + std::to_string(run->pid) + " on " +
                             run->host + "); resume it only once it has died");
  }
  Config config = ParseConfig(run->config, db_path + ": run " + std::to_string(run_id) + " config");
  config.db = db_path;
  const Dataset data = LoadRunData(config);
  if (data.sha256 != run->data_sha256) {
    throw std::runtime_error(db_path + ": run " + std::to_string(run_id) + " read data " +
                             run->data_source + " with SHA-256 " + run->data_sha256 +
                             "; it now reads " + data.sha256 + ": the data changed, not resuming");
  }
  const std::set<std::string> done = store.Stages(run_id);
  log << "pcid: resuming run " << run_id << " (" << done.size() << " of " << db::kStages.size()
      << " stages done, " << store.FittedModels(run_id).size() << " networks stored)\n";
  DescribeData(data, config.protocol.horizon + 1, log);
  store.ReopenRun(run_id);
  WriteAndFinish(config, data, store, run_id, log);
}

std::vector<std::int64_t> ExecuteRuns(const std::vector<Config>& configs,
                                      const std::vector<std::string>& names, std::ostream& log) {
  std::vector<std::int64_t> ids(configs.size(), 0);
  std::mutex log_mutex;
  for (const Config& c : configs) db::ResultsStore create(c.db);  // schemas before writers
  const int threads = configs.empty() ? 1 : std::min(2, std::max(1, configs.front().num_threads));
  ParallelFor(static_cast<std::int64_t>(configs.size()), threads, [&](std::int64_t i) {
    const auto k = static_cast<std::size_t>(i);
    Config c = configs[k];
    c.num_threads = 1;
    const auto t0 = std::chrono::steady_clock::now();
    {
      std::lock_guard<std::mutex> lock(log_mutex);
      log << "pcid: " << names[k] << " started\n" << std::flush;
    }
    std::ostringstream run_log;
    try {
      ids[k] = ExecuteRun(c, run_log);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(log_mutex);
      log << "pcid: " << names[k] << " failed: " << e.what() << "\n" << std::flush;
      throw;
    }
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    char buf[64];
    std::snprintf(buf, sizeof buf, " (%.1f s)\n", secs);
    std::lock_guard<std::mutex> lock(log_mutex);
    log << "pcid: " << names[k] << " complete as run " << ids[k] << buf << std::flush;
  });
  return ids;
}

std::vector<std::int64_t> ExecuteSeedRuns(const Config& config, std::uint64_t first,
                                          std::uint64_t last, std::ostream& log) {
  std::vector<Config> configs;
  std::vector<std::string> names;
  for (std::uint64_t seed = first; seed <= last; ++seed) {
    Config c = config;
    c.seed = seed;
    c.model_out = "";
    configs.push_back(c);
    names.push_back("seed " + std::to_string(seed));
    if (seed == last) break;  // last may be the largest seed
  }
  return ExecuteRuns(configs, names, log);
}

void PrintPooledTable(const std::string& db_path, std::int64_t run_id, std::ostream& out) {
  db::Database db(db_path);
  out << "run " << run_id << ": pooled detection (nominal test rows vs perturbed rows)\n";
  out << "  channel      ROC AUC      AP\n";
  char line[96];
  double prevalence = std::nan("");
  for (const db::ChannelRow& c : db::RunChannels(db, run_id)) {
    const std::string pooled(db::subset::kPooled);
    const double auc = db::Metric(db, run_id, c.channel, pooled, "auc").value_or(std::nan(""));
    const double ap = db::Metric(db, run_id, c.channel, pooled, "ap").value_or(std::nan(""));
    prevalence = db::Metric(db, run_id, c.channel, pooled, "prevalence").value_or(prevalence);
    std::snprintf(line, sizeof line, "  %-10s  %7.4f  %7.4f\n", c.channel.c_str(), auc, ap);
    out << line;
  }
  std::snprintf(line, sizeof line, "  AP prevalence reference: %.4f\n", prevalence);
  out << line;
  out << "  intervals, tables and figures: pcid report --db " << db_path << " --run " << run_id
      << " --format html\n";
}

std::string StaleReason(const std::string& status, const std::string& host, std::int64_t pid,
                        const std::string& heartbeat_at, std::chrono::seconds stale_after) {
  if (status != db::status::kRunning) return "";
  if (host == db::HostName()) {
    if (pid > 0 && (kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM)) return "";
    return "process " + std::to_string(pid) + " on " + host + " is gone";
  }
  const std::int64_t last = ParseUtc(heartbeat_at);
  const std::int64_t age = static_cast<std::int64_t>(std::time(nullptr)) - last;
  if (last >= 0 && age <= stale_after.count()) return "";
  return "no heartbeat from " + host + " since " +
         (heartbeat_at.empty() ? std::string("the start") : heartbeat_at);
}

int ListRuns(const std::string& db_path, bool mark_stale, std::chrono::seconds stale_after,
             std::ostream& out) {
  db::ResultsStore store(db_path);
  int marked = 0;
  out << "| run | status | protocol | seed | label | data | started | duration |\n"
      << "|---|---|---|---|---|---|---|---|\n";
  for (const db::RunRow& r : db::ListRuns(store.db())) {
    std::string status = r.status;
    const std::string stale = StaleReason(r.status, r.host, r.pid, r.heartbeat_at, stale_after);
    if (r.status == db::status::kRunning) {
      status = stale.empty() ? "running (alive)" : "running (stale: " + stale + ")";
    }
    if (!stale.empty() && mark_stale) {
      store.FinishRun(r.run_id, false, "stale: " + stale);
      status = "failed (marked stale: " + stale + ")";
      ++marked;
    }
    const std::int64_t begin = ParseUtc(r.started_at);
    const std::int64_t end =
        r.finished_at.empty() ? ParseUtc(r.heartbeat_at) : ParseUtc(r.finished_at);
    const std::string duration =
        begin >= 0 && end >= begin ? std::to_string(end - begin) + " s" : "-";
    out << "| " << r.run_id << " | " << status << " | " << r.protocol << " | " << r.seed << " | "
        << (r.label.empty() ? "-" : r.label) << " | " << r.data_source << " | " << r.started_at
        << " | " << duration << " |\n";
  }
  return marked;
}

}  // namespace pcid::eval
