#include "eval/run_command.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <ostream>
#include <sstream>
#include <vector>

#include "db/results_store.h"
#include "eval/default_config.h"
#include "eval/parallel.h"
#include "eval/protocol.h"
#include "eval/simulator.h"
#include "eval/training.h"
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

}  // namespace

const char* DefaultConfigText() { return kDefaultConfigToml; }

Config DefaultConfig() { return ParseConfig(kDefaultConfigToml, "configs/pusht.toml (built in)"); }

std::int64_t ExecuteRun(const Config& config, std::ostream& log) {
  db::ResultsStore store(config.db);
  db::RunInfo info;
  info.protocol = config.protocol.name;
  info.seed = static_cast<std::int64_t>(config.seed);
  info.config = ToToml(config);
  info.data_source = config.data.empty() ? "simulator" : config.data;
  info.code_version = kPcidCodeVersion;
  const std::int64_t run_id = store.BeginRun(info);
  log << "pcid: run " << run_id << " started (" << config.protocol.name << " protocol, seed "
      << config.seed << ", database " << config.db << ")\n";
  const bool tty = isatty(fileno(stderr)) && &log == &std::clog;
  const auto t0 = std::chrono::steady_clock::now();
  auto progress = [&](const std::string& stage, std::int64_t done, std::int64_t total) {
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (tty) {
      log << "\r  " << stage << ": " << done << "/" << total << "  (" << std::fixed
          << std::setprecision(1) << secs << " s)" << (done == total ? "\n" : "") << std::flush;
      log.unsetf(std::ios::floatfield);
    } else if (done == total) {
      log << "  " << stage << ": done (" << std::fixed << std::setprecision(1) << secs << " s)\n";
      log.unsetf(std::ios::floatfield);
    }
  };
  try {
    Dataset data;
    if (config.data.empty()) {
      data = SimulateDataset(config.simulator, config.simulator_seed, config.load);
    } else {
      data = LoadDataset(config.data, config.load);
    }
    log << "  data: " << data.source << ": " << data.episodes.size() << " episodes kept, "
        << data.episodes_dropped_short << " dropped as shorter than 33 frames, " << data.frames_read
        << " frames read\n";
    store.db()
        .Prepare("UPDATE runs SET data_source = ?, data_sha256 = ? WHERE run_id = ?")
        .Bind(1, data.source)
        .Bind(2, data.sha256)
        .Bind(3, run_id)
        .Run();
    FitBoard board(log, tty);
    const RunSummary summary = WriteRun(config, data, store, run_id, progress, &board);
    log << "  models saved to " << summary.model_path << "\n";
    store.FinishRun(run_id, true);
  } catch (const std::exception& e) {
    try {
      store.FinishRun(run_id, false, e.what());
    } catch (...) {
    }
    throw;
  }
  return run_id;
}

std::vector<std::int64_t> ExecuteSeedRuns(const Config& config, std::uint64_t first,
                                          std::uint64_t last, std::ostream& log) {
  const auto n = static_cast<std::int64_t>(last - first + 1);
  std::vector<std::int64_t> ids(static_cast<std::size_t>(n), 0);
  std::mutex log_mutex;
  { db::ResultsStore create(config.db); }  // create the schema once, before concurrent writers
  ParallelFor(n, std::min(2, std::max(1, config.num_threads)), [&](std::int64_t i) {
    Config c = config;
    c.seed = first + static_cast<std::uint64_t>(i);
    c.num_threads = 1;
    c.model_out = "";
    const auto t0 = std::chrono::steady_clock::now();
    {
      std::lock_guard<std::mutex> lock(log_mutex);
      log << "pcid: seed " << c.seed << " started\n" << std::flush;
    }
    std::ostringstream run_log;
    try {
      ids[static_cast<std::size_t>(i)] = ExecuteRun(c, run_log);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(log_mutex);
      log << "pcid: seed " << c.seed << " failed: " << e.what() << "\n" << std::flush;
      throw;
    }
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard<std::mutex> lock(log_mutex);
    log << "pcid: seed " << c.seed << " complete as run " << ids[static_cast<std::size_t>(i)]
        << " (" << std::fixed << std::setprecision(1) << secs << " s)\n"
        << std::flush;
    log.unsetf(std::ios::floatfield);
  });
  return ids;
}

void PrintPooledTable(const std::string& db_path, std::int64_t run_id, std::ostream& out) {
  db::Database db(db_path);
  db::Statement st = db.Prepare(
      "SELECT channel, "
      "  MAX(CASE metric WHEN 'auc' THEN value END), MAX(CASE metric WHEN 'ap' THEN value END), "
      "  MAX(CASE metric WHEN 'prevalence' THEN value END) "
      "FROM metrics WHERE run_id = ? AND subset = 'pooled' GROUP BY channel");
  st.Bind(1, run_id);
  struct Row {
    std::size_t order;
    std::string channel;
    double auc, ap;
  };
  std::vector<Row> rows;
  double prevalence = 0.0;
  const std::vector<std::string>& names = ChannelNames();
  while (st.Step()) {
    const std::string ch = st.ColumnText(0);
    const auto pos =
        static_cast<std::size_t>(std::find(names.begin(), names.end(), ch) - names.begin());
    rows.push_back({pos, ch, st.ColumnDouble(1), st.ColumnDouble(2)});
    prevalence = st.ColumnDouble(3);
  }
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.order < b.order; });
  out << "run " << run_id << ": pooled detection (nominal test rows vs perturbed rows)\n";
  out << "  channel      ROC AUC      AP\n";
  char line[96];
  for (const Row& r : rows) {
    std::snprintf(line, sizeof line, "  %-10s  %7.4f  %7.4f\n", r.channel.c_str(), r.auc, r.ap);
    out << line;
  }
  std::snprintf(line, sizeof line, "  AP prevalence reference: %.4f\n", prevalence);
  out << line;
  out << "  intervals, tables and figures: pcid report --db " << db_path << " --run " << run_id
      << " --format html\n";
}

}  // namespace pcid::eval
