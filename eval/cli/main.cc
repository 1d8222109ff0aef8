// pcid: evaluate runtime monitors at the prediction-control interface. The entry point finds
// the subcommand in the command table (eval/cli/common.cc) and turns errors into exit codes:
// 2 for bad usage or config, 1 for data and other errors, 130 for an interruption.
#include <iostream>

#include "eval/cli/cli.h"
#include "eval/config/config.h"
#include "eval/data/dataset.h"
#include "eval/protocol/interrupt.h"
#include "pcid_version.h"

namespace pcid::cli {

int ConfigMain(const Args&) {
  std::cout << eval::DefaultConfigText();
  return 0;
}

int VersionMain(const Args&) {
  std::cout << kPcidCodeVersion << "\n";
  return 0;
}

namespace {

int Dispatch(const std::string& command, const Args& args) {
  for (const Command& c : Commands()) {
    if (command == c.name) return c.main(args);
  }
  std::cerr << "pcid: unknown command '" << command << "'\n\n" << Usage();
  return 2;
}

}  // namespace
}  // namespace pcid::cli

int main(int argc, char** argv) {
  using namespace pcid;
  const std::string command = argc < 2 ? "" : argv[1];
  if (command.empty() || command == "--help" || command == "-h" || command == "help") {
    std::cout << cli::Usage();
    return command.empty() ? 2 : 0;
  }
  try {
    return cli::Dispatch(command, cli::Args(argv + 2, argv + argc));
  } catch (const cli::po::error& e) {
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
