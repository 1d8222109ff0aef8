// `pcid replicate`: the replication study of the paper's detection results (Table 3), and its
// report.
#include "eval/runner/replicate.h"

#include <algorithm>
#include <iostream>

#include "eval/cli/cli.h"
#include "eval/config/config.h"
#include "eval/config/grammar.h"
#include "eval/protocol/interrupt.h"
#include "reports/replication.h"

namespace pcid::cli {

int ReplicateMain(const Args& args) {
  po::options_description opts(
      "pcid replicate [--hypotheses FILE] [--data PATH] [--db FILE] [--out DIR] [options]\n\n"
      "Runs every hypothesis of the hypotheses file (default configs/replication.toml: the\n"
      "paper's text, each compatibility switch alone and combined, rho grids) for its seeds\n"
      "(default 0..4), two runs at a time, into one database with each run labelled by its\n"
      "hypothesis -- runs already complete there are not made again -- then writes the\n"
      "replication report (replication.md, .tex, .html, one CSV per table) from the database:\n"
      "every Table 3 detection result of the paper against every hypothesis, the paper's two\n"
      "qualitative findings, and a verdict per entry.\n\nOptions");
  std::string hypotheses = "configs/replication.toml", config_path, data, db = "replication.sqlite",
              out = "replication_report", seeds, only;
  opts.add_options()("help,h", "show this help")("hypotheses", po::value(&hypotheses),
                                                 "hypotheses file (TOML)")(
      "config", po::value(&config_path), "base config (default: built-in configs/pusht.toml)")(
      "data", po::value(&data), "data for every run (default: the base config's)")(
      "db", po::value(&db), "results database (default replication.sqlite)")(
      "seeds", po::value(&seeds),
      "a seed list (e.g. 0..4): the study's seeds instead of the file's")(
      "only", po::value(&only), "comma-separated hypothesis names to run (default: all)")(
      "out", po::value(&out), "report directory (default replication_report)")(
      "report-only", "write the report from the database without running anything");
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm)) return 0;
  eval::Config base =
      config_path.empty() ? eval::DefaultConfig() : eval::LoadConfigFile(config_path);
  base.db = db;
  if (vm.count("data")) base.data = data;
  eval::ReplicationStudy study = eval::LoadReplicationStudy(hypotheses, base);
  if (!seeds.empty()) study.seeds = eval::ParseSeedList(seeds, "--seeds");
  const std::vector<std::string> names = eval::ParseNameList(only, "--only");
  if (!vm.count("report-only")) {
    eval::InstallInterruptHandler();
    eval::RunReplicationStudy(study, base, names, std::clog);
  }
  reports::ReplicationOptions ro;
  for (const eval::Hypothesis& h : study.hypotheses) {
    if (names.empty() || std::find(names.begin(), names.end(), h.name) != names.end()) {
      ro.hypotheses.push_back(h.name);
    }
  }
  for (const std::string& path : reports::WriteReplicationReport(db, ro, out)) {
    std::cout << path << "\n";
  }
  return 0;
}

}  // namespace pcid::cli
