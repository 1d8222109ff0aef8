#include <algorithm>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "eval/cli/cli.h"

namespace pcid::cli {

const std::vector<Command>& Commands() {
  static const std::vector<Command> k = {
      {"run",
       "fit the predictors, sample windows, perturb them, score every channel, write\n"
       "every row to SQLite and save the fitted models (--resume ID continues a run that died)",
       RunMain},
      {"runs", "list the runs of a database with their status; --stale marks dead runs failed",
       RunsMain},
      {"score", "score proposals online with a saved model set (no database)", ScoreMain},
      {"report", "tables and figures of a run, from the database (md, latex, csv, html)",
       ReportMain},
      {"compare", "several runs side by side: seed-to-seed spread, paired rerun differences",
       CompareMain},
      {"replicate",
       "the paper's Table 3 (detection results) under declared hypotheses, several\n"
       "seeds each, and a replication report",
       ReplicateMain},
      {"sweep",
       "sweeps of seeds x configs x data: plan a sweep file's runs, run them on this\n"
       "machine (local) or as one Slurm job array (slurm), each into its own SQLite shard,\n"
       "and see which tasks are done, failed, running or missing (status)",
       SweepMain},
      {"merge", "copy the complete runs of several databases (a sweep's shards) into one",
       MergeMain},
      {"dump", "print a run's rows in a canonical form without ids, to diff runs across files",
       DumpMain},
      {"export",
       "write a run's proposals (every scored window, in data units) as CSV and NumPy .npz,\n"
       "to score them with a monitor of your own",
       ExportMain},
      {"import-scores",
       "evaluate a monitor of your own: its scores for an exported run's windows become a\n"
       "channel with pcid's metrics, intervals, paired differences and tau",
       ImportScoresMain},
      {"replay",
       "replay recorded PushT episodes in pcid's Chipmunk2D physics and store how far each\n"
       "frame lies from the recording (pusher, block position, block angle)",
       ReplayMain},
      {"config", "print the built-in default configuration (configs/pusht.toml)", ConfigMain},
      {"version", "print the code version recorded in each run", VersionMain},
  };
  return k;
}

std::string Usage() {
  std::ostringstream out;
  out << "pcid - evaluate runtime monitors at the prediction-control interface\n\n"
         "Usage: pcid <command> [options]\n\nCommands:\n";
  std::size_t width = 0;  // the longest name and one space
  for (const Command& c : Commands()) width = std::max(width, std::string(c.name).size() + 1);
  for (const Command& c : Commands()) {
    std::string name = c.name;
    name.resize(width, ' ');
    out << "  " << name;
    for (char ch : std::string(c.summary)) {
      out << ch;
      if (ch == '\n') out << std::string(width + 2, ' ');
    }
    out << "\n";
  }
  out << "\nRun 'pcid <command> --help' for a command's options.\n";
  return out.str();
}

bool ParseOptions(const Args& args, const po::options_description& opts, po::variables_map& vm,
                  const po::positional_options_description& positional) {
  po::store(po::command_line_parser(args).options(opts).positional(positional).run(), vm);
  if (vm.count("help")) {  // before notify: --help needs none of the required options
    std::cout << opts << "\n";
    return false;
  }
  po::notify(vm);
  return true;
}

std::string SelfPath() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("pcid") : self.string();
}

void RequireDatabase(const std::string& path) {
  if (!std::filesystem::exists(path)) throw std::runtime_error(path + ": no such database");
}

}  // namespace pcid::cli
