// pcid: evaluate runtime monitors at the prediction-control interface. A thin command line over
// the eval, db and reports libraries.
#include <boost/program_options.hpp>
#include <iostream>
#include <string>
#include <vector>

#include "db/database.h"
#include "eval/config.h"
#include "eval/dataset.h"
#include "eval/run_command.h"
#include "pcid_version.h"

namespace po = boost::program_options;
using namespace pcid;

namespace {

constexpr const char* kUsage =
    R"(pcid - evaluate runtime monitors at the prediction-control interface

Usage: pcid <command> [options]

Commands:
  run       sample windows, perturb them, score every channel, write every row to SQLite
  config    print the built-in default configuration (configs/pusht.toml)
  version   print the code version recorded in each run

Run 'pcid <command> --help' for a command's options.
)";

int RunMain(const std::vector<std::string>& args) {
  po::options_description opts(
      "pcid run [options]\n\n"
      "Runs the evaluation protocol and writes one run (params, episodes, windows, scores,\n"
      "metrics) into the database, then prints pooled AUC/AP per channel read back from it.\n"
      "With no --data it runs on the embedded PushT pusher simulator.\n\nOptions");
  std::string config_path, data, db, protocol;
  std::uint64_t seed = 0;
  opts.add_options()("help,h", "show this help")(
      "config", po::value(&config_path),
      "TOML configuration (default: built-in configs/pusht.toml)")(
      "data", po::value(&data), "a .zarr replay-buffer directory or a LeRobot-style .csv file")(
      "db", po::value(&db), "results database file (default from config: results.sqlite)")(
      "seed", po::value(&seed), "run seed (overrides the config)")(
      "protocol", po::value(&protocol), "fixed | rerun (overrides the config)");
  po::variables_map vm;
  po::store(po::command_line_parser(args).options(opts).run(), vm);
  po::notify(vm);
  if (vm.count("help")) {
    std::cout << opts << "\n";
    return 0;
  }
  eval::Config config =
      config_path.empty() ? eval::DefaultConfig() : eval::LoadConfigFile(config_path);
  if (vm.count("data")) config.data = data;
  if (vm.count("db")) config.db = db;
  if (vm.count("seed")) config.seed = seed;
  if (vm.count("protocol")) config.protocol.name = protocol;
  eval::ValidateConfig(config, "command line");
  const std::int64_t run_id = eval::ExecuteRun(config, std::clog);
  eval::PrintPooledTable(config.db, run_id, std::cout);
  std::cout << "run_id " << run_id << " complete in " << config.db << "\n";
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
  } catch (const eval::DataError& e) {
    std::cerr << "pcid: data error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "pcid: error: " << e.what() << "\n";
    return 1;
  }
}
