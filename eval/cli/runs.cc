// `pcid runs`: the runs of a database with their status; dead runs marked failed.
#include <iostream>

#include "eval/cli/cli.h"
#include "eval/runner/run_lifecycle.h"

namespace pcid::cli {

int RunsMain(const Args& args) {
  po::options_description opts(
      "pcid runs [--db FILE] [--stale] [--stale-after SECONDS]\n\n"
      "Lists every run of the database with its status, protocol, seed, label, data and\n"
      "duration. A run still marked running is shown as alive, or as stale when its process is\n"
      "gone (same host) or its heartbeat is older than --stale-after (another host). With\n"
      "--stale, stale runs are marked failed with the reason; resume one with\n"
      "'pcid run --resume ID'.\n\nOptions");
  std::string db = "results.sqlite";
  std::int64_t stale_after = eval::kStaleAfter.count();
  opts.add_options()("help,h", "show this help")("db", po::value(&db), "results database")(
      "stale", "mark stale runs failed")("stale-after", po::value(&stale_after),
                                         "heartbeat age (s) after which a run on another host "
                                         "is stale (default 120)");
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm)) return 0;
  RequireDatabase(db);
  const bool mark = vm.count("stale") > 0;
  int marked = 0;
  std::cout << "| run | status | protocol | seed | label | data | started | duration |\n"
            << "|---|---|---|---|---|---|---|---|\n";
  for (const eval::RunState& s : eval::RunStates(db, mark, std::chrono::seconds(stale_after))) {
    const db::RunRow& r = s.row;
    marked += s.marked_stale ? 1 : 0;
    std::cout << "| " << r.run_id << " | " << s.status << " | " << r.protocol << " | " << r.seed
              << " | " << (r.label.empty() ? "-" : r.label) << " | " << r.data_source << " | "
              << r.started_at << " | " << (s.seconds >= 0 ? std::to_string(s.seconds) + " s" : "-")
              << " |\n";
  }
  if (mark) std::cout << marked << " stale run(s) marked failed\n";
  return 0;
}

}  // namespace pcid::cli
