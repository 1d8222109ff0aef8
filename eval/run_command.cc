#include "eval/run_command.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <ostream>

#include "db/results_store.h"
#include "eval/default_config.h"
#include "eval/protocol.h"
#include "eval/simulator.h"
#include "pcid_version.h"

namespace pcid::eval {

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
    WriteRun(config, data, store, run_id, progress);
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

void PrintPooledTable(const std::string& db_path, std::int64_t run_id, std::ostream& out) {
  db::Database db(db_path);
  db::Statement st = db.Prepare(
      "SELECT channel, "
      "  MAX(CASE metric WHEN 'auc' THEN value END), MAX(CASE metric WHEN 'ap' THEN value END), "
      "  MAX(CASE metric WHEN 'prevalence' THEN value END) "
      "FROM metrics WHERE run_id = ? AND subset = 'pooled' GROUP BY channel ORDER BY channel");
  st.Bind(1, run_id);
  out << "run " << run_id << ": pooled detection (nominal test rows vs perturbed rows)\n";
  out << "  channel      ROC AUC      AP\n";
  double prevalence = 0.0;
  while (st.Step()) {
    char line[96];
    std::snprintf(line, sizeof line, "  %-10s  %7.4f  %7.4f\n", st.ColumnText(0).c_str(),
                  st.ColumnDouble(1), st.ColumnDouble(2));
    out << line;
    prevalence = st.ColumnDouble(3);
  }
  char line[96];
  std::snprintf(line, sizeof line, "  AP prevalence reference: %.4f\n", prevalence);
  out << line;
}

}  // namespace pcid::eval
