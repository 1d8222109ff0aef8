// The pcid command line: one file per subcommand, each parsing its options and calling the
// runner, config, reports or monitor libraries -- no work of its own. The table of commands
// (Commands) is the one place a subcommand is registered; `pcid --help` is printed from it.
#pragma once

#include <boost/program_options.hpp>
#include <string>
#include <vector>

namespace pcid::cli {

namespace po = boost::program_options;
using Args = std::vector<std::string>;

struct Command {
  const char* name;
  const char* summary;  // for `pcid --help`; lines after the first are indented by the table
  int (*main)(const Args& args);
};

// Every subcommand, in the order `pcid --help` lists them.
const std::vector<Command>& Commands();

// `pcid --help`: the commands and their summaries.
std::string Usage();

// Parses a subcommand's options into vm; prints the help and returns false for --help.
bool ParseOptions(const Args& args, const po::options_description& opts, po::variables_map& vm,
                  const po::positional_options_description& positional = {});

// The running binary's path (what sweep tasks run), or "pcid".
std::string SelfPath();

// Throws when `path` is not an existing file: "<path>: no such database".
void RequireDatabase(const std::string& path);

int RunMain(const Args& args);
int RunsMain(const Args& args);
int ScoreMain(const Args& args);
int ReportMain(const Args& args);
int CompareMain(const Args& args);
int ReplicateMain(const Args& args);
int SweepMain(const Args& args);
int MergeMain(const Args& args);
int DumpMain(const Args& args);
int ExportMain(const Args& args);
int ImportScoresMain(const Args& args);
int ReplayMain(const Args& args);
int ConfigMain(const Args& args);
int VersionMain(const Args& args);

}  // namespace pcid::cli
