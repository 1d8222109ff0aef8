// `pcid score`: proposals scored online with a saved model set, one CSV line each.
#include <cstdio>
#include <fstream>
#include <iostream>

#include "eval/cli/cli.h"
#include "eval/monitor/channel_catalogue.h"
#include "eval/monitor/monitor.h"

namespace pcid::cli {
namespace {

// "line,trigger,<channel>,...": the header of pcid score's CSV.
void PrintScoreHeader(const std::vector<eval::ChannelId>& channels) {
  std::cout << "line,trigger";
  for (eval::ChannelId id : channels) {
    if (id != eval::ChannelId::kTrigger) std::cout << "," << eval::Info(id).name;
  }
  std::cout << "\n";
}

// Scores every proposal line of `in`, printing one CSV line each; returns the malformed lines'
// count (each reported on stderr, the stream going on).
int ScoreLines(eval::Monitor& monitor, const std::vector<eval::ChannelId>& channels,
               std::istream& in) {
  std::string line;
  std::int64_t line_no = 0;
  int bad = 0;
  eval::Proposal proposal(monitor.shape());
  char buf[32];
  while (std::getline(in, line)) {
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
  return bad;
}

}  // namespace

int ScoreMain(const Args& args) {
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
  const int bad = ScoreLines(monitor, channels, *in);
  std::cout << std::flush;
  return bad ? 1 : 0;
}

}  // namespace pcid::cli
