// pcid: evaluate runtime monitors at the prediction-control interface. A thin command line over
// the eval, db and reports libraries.
#include <algorithm>
#include <boost/program_options.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "db/database.h"
#include "eval/app/config.h"
#include "eval/app/replicate.h"
#include "eval/app/run_command.h"
#include "eval/data/dataset.h"
#include "eval/monitor/channel_catalogue.h"
#include "eval/monitor/monitor.h"
#include "eval/protocol/interrupt.h"
#include "pcid_version.h"
#include "reports/compare.h"
#include "reports/replication.h"
#include "reports/report.h"

namespace po = boost::program_options;
using namespace pcid;

namespace {

constexpr const char* kUsage =
    R"(pcid - evaluate runtime monitors at the prediction-control interface

Usage: pcid <command> [options]

Commands:
  run       fit the predictors, sample windows, perturb them, score every channel, write
            every row to SQLite and save the fitted models (--resume ID continues a run that died)
  runs      list the runs of a database with their status; --stale marks dead runs failed
  score     score proposals online with a saved model set (no database)
  report    tables and figures of a run, from the database (md, latex, csv, html)
  compare   several runs side by side: seed-to-seed spread, paired rerun differences
  replicate the paper's Table 3 (detection results) under declared hypotheses, several
            seeds each, and a replication report
  config    print the built-in default configuration (configs/pusht.toml)
  version   print the code version recorded in each run

Run 'pcid <command> --help' for a command's options.
)";

// Parses a subcommand's options into vm; prints the help and returns false for --help.
bool ParseOptions(const std::vector<std::string>& args, const po::options_description& opts,
                  po::variables_map& vm,
                  const po::positional_options_description& positional = {}) {
  po::store(po::command_line_parser(args).options(opts).positional(positional).run(), vm);
  po::notify(vm);
  if (vm.count("help")) {
    std::cout << opts << "\n";
    return false;
  }
  return true;
}

// "A..B" -> (A, B); po::error on anything else.
std::pair<std::uint64_t, std::uint64_t> ParseSeedRange(const std::string& seeds) {
  const std::size_t dots = seeds.find("..");
  std::uint64_t first = 0, last = 0;
  try {
    if (dots == std::string::npos) throw std::invalid_argument(seeds);
    first = std::stoull(seeds.substr(0, dots));
    last = std::stoull(seeds.substr(dots + 2));
  } catch (const std::exception&) {
    throw po::error("--seeds takes A..B with whole numbers A <= B, not '" + seeds + "'");
  }
  if (first > last || last - first > 10000) {
    throw po::error("--seeds takes A..B with A <= B (at most 10,001 seeds)");
  }
  return {first, last};
}

int ResumeMain(const po::variables_map& vm, const std::string& db) {
  for (const char* other : {"config", "data", "seed", "seeds", "protocol"}) {
    if (vm.count(other))
      throw po::error("--resume takes only --db: the run's stored config is used");
  }
  const std::int64_t run_id = vm["resume"].as<std::int64_t>();
  const std::string db_path = vm.count("db") ? db : eval::DefaultConfig().db;
  eval::InstallInterruptHandler();
  eval::ResumeRun(db_path, run_id, std::clog);
  eval::PrintPooledTable(db_path, run_id, std::cout);
  std::cout << "run_id " << run_id << " complete in " << db_path << "\n";
  return 0;
}

int SeedRunsMain(const eval::Config& config, const std::string& seeds) {
  const auto [first, last] = ParseSeedRange(seeds);
  eval::InstallInterruptHandler();
  const std::vector<std::int64_t> ids = eval::ExecuteSeedRuns(config, first, last, std::clog);
  std::cout << "runs";
  for (std::int64_t id : ids) std::cout << " " << id;
  std::cout << " complete in " << config.db << " (compare them with: pcid compare --db "
            << config.db << ")\n";
  return 0;
}

int RunMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid run [options]\n\n"
      "Runs the evaluation protocol and writes one run (params, episodes, windows, scores,\n"
      "metrics, intervals) into the database, then prints pooled AUC/AP per channel read back\n"
      "from it. With no --data it runs on the embedded PushT pusher simulator.\n\nOptions");
  std::string config_path, data, db, protocol, seeds;
  std::uint64_t seed = 0;
  opts.add_options()("help,h", "show this help")(
      "config", po::value(&config_path),
      "TOML configuration (default: built-in configs/pusht.toml)")(
      "data", po::value(&data),
      "a .zarr replay-buffer directory, a LeRobot-style .csv file or a robomimic .hdf5 file")(
      "db", po::value(&db), "results database file (default from config: results.sqlite)")(
      "seed", po::value(&seed), "run seed in [0, 2^63 - 1] (overrides the config)")(
      "seeds", po::value(&seeds),
      "A..B: one run per seed A, A+1, ..., B into the same database, two at a time")(
      "protocol", po::value(&protocol), "fixed | rerun (overrides the config)")(
      "resume", po::value<std::int64_t>(),
      "continue run ID of --db that died (killed, interrupted, machine lost) from its last "
      "completed stage, with its stored config; its rows equal an uninterrupted run's");
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm)) return 0;
  if (vm.count("resume")) return ResumeMain(vm, db);
  eval::Config config =
      config_path.empty() ? eval::DefaultConfig() : eval::LoadConfigFile(config_path);
  if (vm.count("data")) config.data = data;
  if (vm.count("db")) config.db = db;
  if (vm.count("seed")) config.seed = seed;
  if (vm.count("protocol")) config.protocol.name = protocol;
  eval::ValidateConfig(config, "command line");
  if (!seeds.empty()) return SeedRunsMain(config, seeds);
  eval::InstallInterruptHandler();
  const std::int64_t run_id = eval::ExecuteRun(config, std::clog);
  eval::PrintPooledTable(config.db, run_id, std::cout);
  std::cout << "run_id " << run_id << " complete in " << config.db << "\n";
  return 0;
}

int ReplicateMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid replicate [--hypotheses FILE] [--data PATH] [--db FILE] [--out DIR] [options]\n\n"
      "Runs every hypothesis of the hypotheses file (default configs/replication.toml: the\n"
      "paper's text, each compatibility switch alone and combined, rho grids) for its seeds\n"
      "(default 0..4), two runs at a time, into one database with each run labelled by its\n"
      "hypothesis -- runs already complete there are not made again -- then writes the\n"
      "replication report (replication.md, replication.html) from the database: every Table 3\n"
      "detection result of the paper against every hypothesis, the paper's two qualitative\n"
      "findings, and a verdict per entry.\n\nOptions");
  std::string hypotheses = "configs/replication.toml", config_path, data, db = "replication.sqlite",
              out = "replication_report", seeds, only;
  opts.add_options()("help,h", "show this help")("hypotheses", po::value(&hypotheses),
                                                 "hypotheses file (TOML)")(
      "config", po::value(&config_path), "base config (default: built-in configs/pusht.toml)")(
      "data", po::value(&data), "data for every run (default: the base config's)")(
      "db", po::value(&db), "results database (default replication.sqlite)")(
      "seeds", po::value(&seeds), "A..B: the study's seeds instead of the file's")(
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
  if (!seeds.empty()) {
    const auto [first, last] = ParseSeedRange(seeds);
    study.seeds.clear();
    for (std::uint64_t s = first; s <= last; ++s) study.seeds.push_back(s);
  }
  std::vector<std::string> names;
  for (std::size_t at = 0; !only.empty() && at != std::string::npos;) {
    const std::size_t comma = only.find(',', at);
    names.push_back(only.substr(at, comma == std::string::npos ? comma : comma - at));
    at = comma == std::string::npos ? comma : comma + 1;
  }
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

int RunsMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid runs [--db FILE] [--stale] [--stale-after SECONDS]\n\n"
      "Lists every run of the database with its status, protocol, seed, label, data and\n"
      "duration. A run still marked running is shown as alive, or as stale when its process is\n"
      "gone (same host) or its heartbeat is older than --stale-after (another host). With\n"
      "--stale, stale runs are marked failed with the reason; resume one with\n"
      "'pcid run --resume ID'.\n\nOptions");
  std::string db = "results.sqlite";
  std::int64_t stale_after = 120;
  opts.add_options()("help,h", "show this help")("db", po::value(&db), "results database")(
      "stale", "mark stale runs failed")("stale-after", po::value(&stale_after),
                                         "heartbeat age (s) after which a run on another host "
                                         "is stale (default 120)");
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm)) return 0;
  if (!std::filesystem::exists(db)) throw std::runtime_error(db + ": no such database");
  const int marked =
      eval::ListRuns(db, vm.count("stale") > 0, std::chrono::seconds(stale_after), std::cout);
  if (vm.count("stale")) std::cout << marked << " stale run(s) marked failed\n";
  return 0;
}

int ReportMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid report --db FILE [--run ID] [--format md|latex|csv|html] [--out DIR]\n\n"
      "Writes the paper's tables for one run -- detection with 95 % episode-bootstrap intervals\n"
      "(Table 3), paired differences, rollout RMSE, per-family AUC, detection by family and\n"
      "rho, the trigger's operating point, the plant fit, each channel's meaning -- read from\n"
      "the database alone. html adds SVG figures in one self-contained page; csv writes one\n"
      "file per table with full-precision numbers.\n\nOptions");
  std::string db = "results.sqlite", format = "md", out = "report";
  std::int64_t run = 0;
  opts.add_options()("help,h", "show this help")("db", po::value(&db), "results database")(
      "run", po::value(&run), "run id (default: the latest complete run)")(
      "format", po::value(&format), "md | latex | csv | html (default md)")(
      "out", po::value(&out), "output directory (default ./report)");
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm)) return 0;
  for (const std::string& path : reports::WriteReport(db, run, format, out)) {
    std::cout << path << "\n";
  }
  return 0;
}

int CompareMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid compare --db FILE [RUN_ID ...]\n\n"
      "Prints (Markdown) the pooled AUC and AP of every main channel for each run with the\n"
      "mean, standard deviation and range across runs (seed-to-seed spread; fixed and rerun\n"
      "protocols side by side), and for each rerun-protocol run the paired AUC differences\n"
      "between consecutive rho values of every family with cluster-bootstrap intervals. With\n"
      "no run ids, every complete run in the database.\n\nOptions");
  std::string db = "results.sqlite";
  std::vector<std::int64_t> runs;
  reports::CompareOptions co;
  opts.add_options()("help,h", "show this help")("db", po::value(&db), "results database")(
      "replicates", po::value(&co.replicates), "bootstrap replicates (default 2000)")(
      "run", po::value(&runs)->multitoken(), "run ids (also accepted as plain arguments)");
  po::positional_options_description positional;
  positional.add("run", -1);
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm, positional)) return 0;
  if (!std::filesystem::exists(db)) throw std::runtime_error(db + ": no such database");
  db::Database database(db);
  std::cout << reports::CompareRuns(database, runs, co);
  return 0;
}

int ScoreMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid score --model FILE [--input FILE | -]\n\n"
      "Scores proposals with a model set saved by 'pcid run' and prints one CSV line per\n"
      "proposal: line, trigger, then every channel. Each input line is one proposal in the\n"
      "data's own units: the K + 1 states (d_z numbers each) then the K commands (d_a each),\n"
      "comma-separated -- for PushT 130 numbers, 33 positions (x, y) then 32 goals (x, y).\n"
      "Blank lines and lines starting with '#' are skipped. A malformed line gets an error on\n"
      "stderr and the stream goes on; the exit code is 1 if any line was malformed.\n\nOptions");
  std::string model, input = "-";
  opts.add_options()("help,h", "show this help")("model", po::value(&model),
                                                 "model file written by pcid run")(
      "input", po::value(&input), "proposal file, or - for standard input (default)");
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm)) return 0;
  if (model.empty()) throw po::error("--model is required");
  eval::Monitor monitor = eval::Monitor::Load(model);
  const std::vector<eval::ChannelId> channels = eval::ActiveChannels(monitor.models());
  std::ifstream file;
  std::istream* in = &std::cin;
  if (input != "-") {
    file.open(input);
    if (!file) throw std::runtime_error(input + ": cannot open input");
    in = &file;
  }
  std::cout << "line,trigger";
  for (eval::ChannelId id : channels) {
    if (id != eval::ChannelId::kTrigger) std::cout << "," << eval::Info(id).name;
  }
  std::cout << "\n";
  std::string line;
  std::int64_t line_no = 0;
  int bad = 0;
  eval::Proposal proposal(monitor.shape());
  char buf[32];
  while (std::getline(*in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#' || line.find_first_not_of(" \t\r") == std::string::npos) {
      continue;
    }
    if (auto err = eval::ParseProposalLine(line, monitor.shape(), proposal)) {
      std::cerr << "pcid score: line " << line_no << ": " << *err << "\n";
      ++bad;
      continue;
    }
    const eval::MonitorResult r = monitor.Score(proposal);
    std::cout << line_no << "," << (r.trigger ? 1 : 0);
    for (eval::ChannelId id : channels) {
      if (id == eval::ChannelId::kTrigger) continue;
      std::snprintf(buf, sizeof buf, "%.9g", r.scores[id]);
      std::cout << "," << buf;
    }
    std::cout << "\n";
  }
  std::cout << std::flush;
  return bad ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
      std::string(argv[1]) == "help") {
    std::cout << kUsage;
    return argc < 2 ? 2 : 0;
  }
  const std::string command = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  try {
    if (command == "run") return RunMain(args);
    if (command == "score") return ScoreMain(args);
    if (command == "runs") return RunsMain(args);
    if (command == "replicate") return ReplicateMain(args);
    if (command == "report") return ReportMain(args);
    if (command == "compare") return CompareMain(args);
    if (command == "config") {
      std::cout << eval::DefaultConfigText();
      return 0;
    }
    if (command == "version") {
      std::cout << kPcidCodeVersion << "\n";
      return 0;
    }
    std::cerr << "pcid: unknown command '" << command << "'\n\n" << kUsage;
    return 2;
  } catch (const po::error& e) {
    std::cerr << "pcid " << command << ": " << e.what() << " (see 'pcid " << command
              << " --help')\n";
    return 2;
  } catch (const eval::ConfigError& e) {
    std::cerr << "pcid: config error: " << e.what() << "\n";
    return 2;
  } catch (const eval::Interruption& e) {
    std::cerr << "pcid: " << e.what() << "; the run is marked failed\n";
    return 130;
  } catch (const eval::DataError& e) {
    std::cerr << "pcid: data error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "pcid: error: " << e.what() << "\n";
    return 1;
  }
}
