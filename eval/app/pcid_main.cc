// pcid: evaluate runtime monitors at the prediction-control interface. A thin command line over
// the eval, db and reports libraries.
#include <algorithm>
#include <boost/program_options.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "db/database.h"
#include "db/dump.h"
#include "db/merge.h"
#include "db/queries.h"
#include "db/results_store.h"
#include "eval/app/config.h"
#include "eval/app/replicate.h"
#include "eval/app/run_command.h"
#include "eval/app/sweep.h"
#include "eval/app/sweep_tasks.h"
#include "eval/data/dataset.h"
#include "eval/monitor/channel_catalogue.h"
#include "eval/monitor/monitor.h"
#include "eval/protocol/interrupt.h"
#include "eval/protocol/physics_replay.h"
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
  sweep     sweeps of seeds x configs x data: plan a sweep file's runs, run them on this
            machine (local) or as one Slurm job array (slurm), each into its own SQLite shard,
            and see which tasks are done, failed, running or missing (status)
  merge     copy the complete runs of several databases (a sweep's shards) into one
  dump      print a run's rows in a canonical form without ids, to diff runs across files
  replay    replay recorded PushT episodes in pcid's Chipmunk2D physics and store how far each
            frame lies from the recording (pusher, block position, block angle)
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
      "(Table 3) and the operating points beside AUC and AP (fpr_at_95tpr, tpr_at_5fpr,\n"
      "aupr_in, aupr_out, detection_error), paired differences, rollout RMSE, per-family AUC,\n"
      "detection by family and rho, the trigger's operating point, the plant fit, each\n"
      "channel's meaning (Table 1: what it supports, what it does not establish) and the\n"
      "predicted-dynamics audit (each predictor's rollouts scored as proposals against the\n"
      "nominal rows and each tau) -- read from the database alone. html adds SVG figures in\n"
      "one self-contained page; csv writes one file per table with full-precision numbers.\n\n"
      "Options");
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

// "line,trigger,<channel>,...": the header of pcid score's CSV.
void PrintScoreHeader(const std::vector<eval::ChannelId>& channels) {
  std::cout << "line,trigger";
  for (eval::ChannelId id : channels) {
    if (id != eval::ChannelId::kTrigger) std::cout << "," << eval::Info(id).name;
  }
  std::cout << "\n";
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
  // Proposal lines carry no physical state: d_sim is not scored here (see Monitor::Score).
  const std::vector<eval::ChannelId> channels = eval::ChannelsWithoutPhysics(monitor.models());
  std::ifstream file;
  std::istream* in = &std::cin;
  if (input != "-") {
    file.open(input);
    if (!file) throw std::runtime_error(input + ": cannot open input");
    in = &file;
  }
  PrintScoreHeader(channels);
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
    eval::MonitorResult r;
    try {
      r = monitor.Score(proposal);
    } catch (const std::invalid_argument& e) {  // a value that overflows when standardized
      std::cerr << "pcid score: line " << line_no << ": " << e.what() << "\n";
      ++bad;
      continue;
    }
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

// ---- sweeps, merge, dump --------------------------------------------------------------------

constexpr const char* kSweepUsage =
    R"(pcid sweep <subcommand> [options]

A sweep file (TOML) declares a base config and axes -- seeds, data paths, protocols, any config
key, named sets of overrides, the hypotheses of a replication file -- whose cartesian product is
a numbered list of runs (data outermost, then protocol, then every [[axis]] in file order, seeds
innermost). Every run becomes one task with its own SQLite shard, DIR/shards/task-<i>.sqlite;
'pcid merge' gathers the shards into one database. See the README, "Sweeps on a cluster".

Subcommands:
  plan FILE                       print the expansion: task, label, seed, overrides
  local [FILE] --out DIR [-j N]   run the tasks on this machine, N at a time (default 2)
  slurm [FILE] --out DIR          write DIR/sweep.sbatch, one Slurm job array with one task
        [--submit] [--only I,J]   per run; --submit submits it (or only tasks I, J) with sbatch
  status DIR [--wait]             done, failed, running, pending or missing, per task
  task DIR I                      what array task I runs (make, resume or skip run I)

FILE may be left out once DIR holds the sweep: its stored tasks are used. A task run again
resumes its run from the last committed stage, or does nothing if it is complete.
Run 'pcid sweep <subcommand> --help' for its options.

Sweep file:
  label = "rho-study"                 # prefix of every run's label (optional)
  config = "../configs/pusht.toml"    # base config, relative to the file; or an inline [base]
  seeds = "0..4"                      # or [0, 1, 2]; default: the base config's seed
  data = ["simulator", "/data/pusht_cchi_v7_replay.zarr"]     # optional axis
  protocol = ["fixed", "rerun"]       # optional axis
  [[axis]]                            # one config key, each value in turn
  key = "protocol.windows_per_cell"
  values = [100, 175]
  [[axis]]                            # named sets of overrides (each may have its own seeds)
  name = "compat"
  variants = [{ name = "text" },
              { name = "scales", overrides = { "compat.scale_differences" = "concatenated" } }]
  [[axis]]                            # the hypotheses of a replication file, as variants
  hypotheses = "../configs/replication.toml"
  only = ["text", "scales"]
  [slurm]                             # sbatch options; flags of 'pcid sweep slurm' override
  partition = "cpu"                   # also: account, qos, job_name, requeue, pcid, extra = [...]
  time = "00:30:00"
  mem = "2G"
  cpus_per_task = 2
  array_limit = 8                     # at most 8 tasks at once
  scratch = "$TMPDIR"                 # shard on node-local disk, copied into DIR at the end

Example:
  pcid sweep plan rho.toml
  pcid sweep slurm rho.toml --out sweeps/rho --submit
  pcid sweep status sweeps/rho                       # then, for the failed ones:
  pcid sweep slurm --out sweeps/rho --only 3,7 --submit
  pcid merge rho.sqlite sweeps/rho
)";

std::string SelfPath() {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("pcid") : self.string();
}

// The sweep directory for `local` and `slurm`: FILE expanded into DIR, or DIR's stored tasks.
std::string SweepDir(const std::string& file, const std::string& out, eval::SlurmOptions* slurm) {
  if (out.empty()) throw po::error("--out DIR is required");
  if (file.empty()) {
    if (!std::filesystem::exists(eval::TaskConfigPath(out, 0))) {
      throw po::error(out + " holds no sweep yet: give the sweep FILE");
    }
    if (slurm) *slurm = eval::StoredSlurmOptions(out);
    return std::filesystem::absolute(out).lexically_normal().string();
  }
  const eval::Sweep sweep = eval::LoadSweep(file);
  if (slurm) *slurm = sweep.slurm;
  return eval::PrepareSweepDir(sweep, out);
}

int SweepPlanMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid sweep plan FILE\n\nPrints the runs a sweep file expands to: task index, label, "
      "seed and the\nconfig overrides of each, after checking every run's config.\n\nOptions");
  std::string file;
  opts.add_options()("help,h", "show this help")("file", po::value(&file), "sweep file");
  po::positional_options_description positional;
  positional.add("file", 1);
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm, positional)) return 0;
  if (file.empty()) throw po::error("give the sweep FILE");
  eval::PrintPlan(eval::LoadSweep(file), std::cout);
  return 0;
}

int SweepLocalMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid sweep local [FILE] --out DIR [-j N] [--only LIST]\n\n"
      "Runs the sweep's tasks on this machine, N at a time, each as its own process writing\n"
      "its own shard DIR/shards/task-<i>.sqlite (log in DIR/logs/local-task-<i>.out): the\n"
      "same directory 'pcid sweep slurm' writes, so either can continue the other. Tasks\n"
      "already done are skipped; a failed or killed one resumes its run. Exit code 0 when\n"
      "every task asked for is done, 1 otherwise.\n\nOptions");
  std::string file, out, only;
  int jobs = 2;
  opts.add_options()("help,h", "show this help")("file", po::value(&file), "sweep file")(
      "out", po::value(&out), "sweep directory")("jobs,j", po::value(&jobs),
                                                 "tasks at a time (default 2)")(
      "only", po::value(&only), "task indices to run, e.g. 3,5 or 0-9 (default: all)");
  po::positional_options_description positional;
  positional.add("file", 1);
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm, positional)) return 0;
  const std::string dir = SweepDir(file, out, nullptr);
  const std::vector<int> tasks =
      only.empty() ? std::vector<int>{} : eval::ParseTaskList(only, eval::SweepTaskCount(dir));
  eval::InstallInterruptHandler();
  const int not_done = eval::RunSweepLocal(dir, tasks, jobs, SelfPath(), std::clog);
  std::cout << (not_done ? std::to_string(not_done) + " task(s) not done" : "every task done")
            << "; status: pcid sweep status " << dir << "\n";
  if (eval::Interrupted()) return 130;
  return not_done ? 1 : 0;
}

// The [slurm] options given as flags replace the sweep file's.
void AddSlurmFlags(po::options_description& opts, eval::SlurmOptions& f) {
  opts.add_options()("partition", po::value(&f.partition), "sbatch --partition")(
      "account", po::value(&f.account), "sbatch --account")(
      "qos", po::value(&f.qos), "sbatch --qos")("time", po::value(&f.time),
                                                "sbatch --time per task, e.g. 01:00:00")(
      "cpus-per-task", po::value(&f.cpus_per_task), "sbatch --cpus-per-task (fit threads)")(
      "mem", po::value(&f.mem), "sbatch --mem per task, e.g. 4G")(
      "array-limit", po::value(&f.array_limit), "at most N tasks at once (--array=...%N)")(
      "scratch", po::value(&f.scratch),
      "node-local directory each task writes its shard in, copied back to DIR when the run "
      "ends (e.g. '$TMPDIR')")("sbatch-arg", po::value(&f.extra)->composing(),
                               "a further sbatch option (repeatable)")(
      "pcid", po::value(&f.pcid), "the pcid binary tasks run (default: this one)");
}

void ApplySlurmFlags(const po::variables_map& vm, const eval::SlurmOptions& f,
                     eval::SlurmOptions& s) {
  if (vm.count("partition")) s.partition = f.partition;
  if (vm.count("account")) s.account = f.account;
  if (vm.count("qos")) s.qos = f.qos;
  if (vm.count("time")) s.time = f.time;
  if (vm.count("cpus-per-task")) s.cpus_per_task = f.cpus_per_task;
  if (vm.count("mem")) s.mem = f.mem;
  if (vm.count("array-limit")) s.array_limit = f.array_limit;
  if (vm.count("scratch")) s.scratch = f.scratch;
  if (vm.count("sbatch-arg")) s.extra = f.extra;
  if (vm.count("pcid")) s.pcid = f.pcid;
  if (s.cpus_per_task < 1) throw po::error("--cpus-per-task must be >= 1");
  if (s.pcid.empty()) s.pcid = SelfPath();
}

int SweepSlurmMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid sweep slurm [FILE] --out DIR [--submit] [--only LIST] [sbatch options]\n\n"
      "Writes the sweep's tasks into DIR and DIR/sweep.sbatch: one 'sbatch --array=0-(n-1)'\n"
      "job whose task i runs 'pcid sweep task DIR i', run i into its own shard\n"
      "DIR/shards/task-<i>.sqlite (DIR must be on a disk the nodes share; give --scratch to\n"
      "write shards on node-local disk meanwhile). Options come from the sweep file's [slurm]\n"
      "table, then these flags. --submit runs sbatch; with --only, just those tasks, e.g.\n"
      "the failed ones 'pcid sweep status DIR' lists. FILE may be left out once DIR holds the\n"
      "sweep.\n\nOptions");
  std::string file, out, only;
  eval::SlurmOptions flags;
  opts.add_options()("help,h", "show this help")("file", po::value(&file), "sweep file")(
      "out", po::value(&out), "sweep directory")("submit", "submit the job array with sbatch")(
      "only", po::value(&only), "task indices to submit, e.g. 3,5 or 0-9 (default: all)");
  AddSlurmFlags(opts, flags);
  po::positional_options_description positional;
  positional.add("file", 1);
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm, positional)) return 0;
  eval::SlurmOptions slurm;
  const std::string dir = SweepDir(file, out, &slurm);
  ApplySlurmFlags(vm, flags, slurm);
  const std::string script = eval::WriteSbatchScript(dir, slurm, slurm.pcid);
  const int n = eval::SweepTaskCount(dir);
  const std::vector<int> tasks = only.empty() ? std::vector<int>{} : eval::ParseTaskList(only, n);
  if (!vm.count("submit")) {
    std::cout << "wrote " << script << " (" << n << " tasks); submit it with: sbatch "
              << (only.empty() ? "" : "--array=" + only + " ") << script
              << "\n  (or add --submit)\n";
    return 0;
  }
  const std::string job = eval::SubmitSweep(dir, tasks, slurm);
  std::cout << "submitted job " << job << ": " << (tasks.empty() ? n : tasks.size())
            << " task(s) of " << dir << "; status: pcid sweep status " << dir << "\n";
  return 0;
}

int SweepStatusMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid sweep status DIR [--wait [--interval S]]\n\n"
      "Shows each task of a sweep directory as done (its shard holds a complete run), failed\n"
      "(the run failed, or its process died), running, pending (queued in Slurm) or missing\n"
      "(no shard), read from the shards and from squeue for the jobs DIR recorded, with the\n"
      "commands that run the failed and missing tasks again and merge the done ones. --wait\n"
      "waits until no task is running or pending. Exit code 0 when every task is done, 1\n"
      "otherwise.\n\nOptions");
  std::string dir;
  double interval = 5;
  opts.add_options()("help,h", "show this help")("dir", po::value(&dir), "sweep directory")(
      "wait", "wait until no task is running or pending")(
      "interval", po::value(&interval), "seconds between checks with --wait (default 5)");
  po::positional_options_description positional;
  positional.add("dir", 1);
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm, positional)) return 0;
  if (dir.empty()) throw po::error("give the sweep directory DIR");
  std::vector<eval::TaskStatus> status = eval::SweepStatus(dir);
  const auto active = [&] {
    return std::count_if(status.begin(), status.end(), [](const eval::TaskStatus& s) {
      return s.state == "running" || s.state == "pending";
    });
  };
  while (vm.count("wait") && active() > 0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(std::max(0.1, interval)));
    status = eval::SweepStatus(dir);
  }
  eval::PrintSweepStatus(dir, status, std::cout);
  const bool all_done = std::all_of(status.begin(), status.end(),
                                    [](const eval::TaskStatus& s) { return s.state == "done"; });
  return all_done ? 0 : 1;
}

int SweepTaskMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid sweep task DIR I [--threads N] [--scratch PATH]\n\n"
      "Runs task I of a sweep directory: its run into DIR/shards/task-<I>.sqlite, resumed from\n"
      "the last committed stage if an earlier attempt failed or was killed, nothing if it is\n"
      "complete. This is what each Slurm array task and each 'pcid sweep local' process\n"
      "runs.\n\nOptions");
  std::string dir;
  int task = -1;
  eval::TaskOptions o;
  opts.add_options()("help,h", "show this help")("dir", po::value(&dir), "sweep directory")(
      "task", po::value(&task), "task index")("threads", po::value(&o.threads),
                                              "fit threads (default: the config's)")(
      "scratch", po::value(&o.scratch), "write the shard here, copy it to DIR at the end");
  po::positional_options_description positional;
  positional.add("dir", 1).add("task", 1);
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm, positional)) return 0;
  if (dir.empty() || task < 0) throw po::error("give the sweep directory DIR and task index I");
  eval::InstallInterruptHandler();
  const std::int64_t run = eval::RunSweepTask(dir, task, o, std::clog);
  std::cout << "task " << task << ": run " << run << " complete in " << eval::ShardPath(dir, task)
            << "\n";
  return 0;
}

int SweepMain(const std::vector<std::string>& args) {
  const std::string sub = args.empty() ? "" : args.front();
  const std::vector<std::string> rest(args.begin() + (args.empty() ? 0 : 1), args.end());
  if (sub == "plan") return SweepPlanMain(rest);
  if (sub == "local") return SweepLocalMain(rest);
  if (sub == "slurm") return SweepSlurmMain(rest);
  if (sub == "status") return SweepStatusMain(rest);
  if (sub == "task") return SweepTaskMain(rest);
  std::cout << kSweepUsage;
  if (sub == "--help" || sub == "-h" || sub == "help") return 0;
  if (!sub.empty()) std::cerr << "pcid sweep: unknown subcommand '" << sub << "'\n";
  return 2;
}

// Merge inputs: files as given, a sweep directory as its shards in task order.
std::vector<std::string> ShardArguments(const std::vector<std::string>& args) {
  std::vector<std::string> out;
  for (const std::string& a : args) {
    if (!std::filesystem::is_directory(a)) {
      out.push_back(a);
      continue;
    }
    const std::vector<std::string> shards = eval::SweepShards(a);
    out.insert(out.end(), shards.begin(), shards.end());
  }
  return out;
}

void PrintMergeResult(const db::MergeResult& r, const std::string& out_path, double secs) {
  for (const db::MergeEntry& e : r.merged) {
    std::cout << "  run " << e.run_id << " <- " << e.shard << " run " << e.shard_run_id << " ("
              << (e.label.empty() ? "no label" : e.label) << ", seed " << e.seed << ", " << e.status
              << (e.replaced ? ", replacing an incomplete copy" : "") << ")\n";
  }
  for (const db::MergeEntry& e : r.skipped) {
    std::cout << "  skipped " << e.shard << " run " << e.shard_run_id << " ("
              << (e.label.empty() ? "no label" : e.label) << ", seed " << e.seed
              << "): " << e.reason << "\n";
  }
  for (const std::string& c : r.added_columns) std::cout << "  added column " << c << "\n";
  char rate[64];
  std::snprintf(rate, sizeof rate, "%.2f s, %.0f rows/s", secs,
                secs > 0 ? static_cast<double>(r.TotalRows()) / secs : 0.0);
  std::cout << "merged " << r.merged.size() << " run(s), " << r.TotalRows() << " rows, into "
            << out_path << " (" << rate << "); " << r.skipped.size() << " skipped\n";
}

int MergeMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid merge OUT.sqlite SHARD... [--include-incomplete]\n\n"
      "Copies the complete runs of every SHARD (a results database; a sweep directory stands\n"
      "for its shards in task order) into OUT, created if missing: each run gets a new run id\n"
      "and every row that hangs off it (params, episodes, windows, scores, metrics, fits,\n"
      "fitted models, stages, intervals, paired tests, rollouts, channel catalogue) comes with\n"
      "it, window ids renumbered. Runs are known by their UUID, so a run OUT already holds is\n"
      "not copied again: merging the same shard twice adds nothing. Runs not complete are\n"
      "listed and skipped (--include-incomplete copies them; a complete run later replaces its\n"
      "incomplete copy). Every column of every table is carried over, read from the files.\n"
      "Shards are checked first (readable, intact, same schema version); the merge is one\n"
      "transaction, so on any error OUT is left as it was.\n\n"
      "  pcid merge merged.sqlite sweeps/rho            # every shard of a sweep directory\n"
      "  pcid merge all.sqlite a.sqlite b.sqlite        # databases from several machines\n"
      "  pcid compare --db merged.sqlite                # then query it as any database\n\n"
      "Options");
  std::vector<std::string> files;
  db::MergeOptions o;
  opts.add_options()("help,h", "show this help")("include-incomplete",
                                                 po::bool_switch(&o.include_incomplete),
                                                 "also copy runs that are running or failed")(
      "files", po::value(&files)->multitoken(), "OUT then the shards");
  po::positional_options_description positional;
  positional.add("files", -1);
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm, positional)) return 0;
  if (files.size() < 2) throw po::error("give OUT.sqlite and at least one SHARD");
  const std::vector<std::string> shards =
      ShardArguments(std::vector<std::string>(files.begin() + 1, files.end()));
  const auto t0 = std::chrono::steady_clock::now();
  const db::MergeResult r = db::MergeShards(files.front(), shards, o);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  PrintMergeResult(r, files.front(), secs);
  return 0;
}

int DumpMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid dump --db FILE [RUN_ID ...]\n\n"
      "Prints the rows of runs in a canonical text form: run and window ids replaced by their\n"
      "order within the run, what differs between two identical runs left out (timestamps,\n"
      "fit seconds, paths, config text), doubles in shortest round-trip form. Two runs with\n"
      "the same dump have the same rows. With no ids, every complete run, ordered by label,\n"
      "seed and id, each after a '# run <label> seed <seed>' line: the dumps of a merged\n"
      "database and of one process's database then compare with diff.\n\nOptions");
  std::string db_path;
  std::vector<std::int64_t> runs;
  opts.add_options()("help,h", "show this help")("db", po::value(&db_path), "results database")(
      "run", po::value(&runs)->multitoken(), "run ids (also accepted as plain arguments)");
  po::positional_options_description positional;
  positional.add("run", -1);
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm, positional)) return 0;
  if (!std::filesystem::exists(db_path)) throw std::runtime_error(db_path + ": no such database");
  db::Database database(db_path, db::OpenMode::kReadOnly);
  std::vector<db::RunRow> rows;
  for (const db::RunRow& r : db::ListRuns(database)) {
    const bool asked = std::find(runs.begin(), runs.end(), r.run_id) != runs.end();
    if (runs.empty() ? r.status == db::status::kComplete : asked) rows.push_back(r);
  }
  std::stable_sort(rows.begin(), rows.end(), [](const db::RunRow& a, const db::RunRow& b) {
    return std::tie(a.label, a.seed) < std::tie(b.label, b.seed);
  });
  for (const db::RunRow& r : rows) {
    std::cout << "# run " << (r.label.empty() ? "-" : r.label) << " seed " << r.seed << "\n"
              << db::DumpRun(database, r.run_id);
  }
  return 0;
}

void PrintReplaySummary(const std::vector<eval::EpisodeReplay>& replays) {
  double worst[3] = {0, 0, 0};
  for (const eval::EpisodeReplay& r : replays) {
    for (int q = 0; q < 3; ++q) worst[q] = std::max(worst[q], r.deviation.quantity[q].max);
  }
  const std::size_t n = replays.size();
  std::printf("episodes replayed: %zu\n", n);
  std::printf("block within 1e-3 px and 1e-5 rad over the whole episode: %lld of %zu\n",
              static_cast<long long>(eval::CountBlockWithin(replays, 1e-3, 1e-5)), n);
  std::printf("block within 1 px and 0.01 rad over the whole episode:    %lld of %zu\n",
              static_cast<long long>(eval::CountBlockWithin(replays, 1.0, 0.01)), n);
  std::printf("worst deviation: pusher %.3g px, block %.3g px, block %.3g rad\n", worst[0],
              worst[1], worst[2]);
}

int ReplayMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid replay --data PATH [--db FILE] [--config FILE] [--initial "
      "first_frame|reset_seed|auto]\n\n"
      "Replays every recorded episode in pcid's PushT physics (Chipmunk2D, set up as the\n"
      "environment that recorded the demonstrations): the first recorded state is set, the\n"
      "recorded commands are executed, and every frame is compared with the recording. The\n"
      "per-episode maxima (pusher_px, block_px, block_rad; angles modulo 2 pi) go into the\n"
      "replays and replay_deviations tables; a summary is printed. The data must hold PushT's\n"
      "full state: for the zarr replay buffer pcid takes all five state columns; with --config\n"
      "the [data] keys choose them.\n\n"
      "  pcid replay --data ../shared/data/pusht/pusht_cchi_v7_replay.zarr --db replay.sqlite\n"
      "  sqlite3 replay.sqlite \"SELECT quantity, MAX(max_deviation) FROM replay_deviations\n"
      "                          GROUP BY quantity\"\n\nOptions");
  std::string data, db_path = "results.sqlite", config_path, initial = "first_frame";
  opts.add_options()("help,h", "show this help")("data", po::value(&data),
                                                 "a .zarr, .csv or .hdf5 data set")(
      "db", po::value(&db_path), "results database (default results.sqlite)")(
      "config", po::value(&config_path), "TOML configuration whose [data] keys are used")(
      "initial", po::value(&initial),
      "how each episode starts: first_frame (its first recorded state), reset_seed (the reset "
      "state of seed = episode id, set in the reference's legacy order, as diffusion_policy's "
      "recorder began each episode), or auto (reset_seed where it reproduces the first frame)");
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm)) return 0;
  if (data.empty()) throw po::error("--data is required: the recorded PushT episodes to replay");
  eval::LoadOptions load;
  if (!config_path.empty()) {
    load = eval::LoadConfigFile(config_path).load;
  } else {
    load.zarr_state_columns = {0, 1, 2, 3, 4};
  }
  load.min_frames = 2;
  const std::optional<physics::InitialState> start = physics::ParseInitialState(initial);
  if (!start)
    throw po::error("--initial takes first_frame, reset_seed or auto, not '" + initial + "'");
  const eval::Dataset dataset = eval::LoadDataset(data, load);
  const std::vector<eval::EpisodeReplay> replays = eval::ReplayDataset(dataset, *start);
  db::ResultsStore store(db_path);
  const std::int64_t id = eval::StoreReplay(store.db(), dataset, replays, *start);
  PrintReplaySummary(replays);
  std::cout << "replay_id " << id << " stored in " << db_path << "\n";
  return 0;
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
    if (command == "sweep") return SweepMain(args);
    if (command == "merge") return MergeMain(args);
    if (command == "dump") return DumpMain(args);
    if (command == "replay") return ReplayMain(args);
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
