// `pcid compare`: several runs side by side.
#include "reports/compare.h"

#include <filesystem>
#include <iostream>

#include "db/database.h"
#include "eval/cli/cli.h"

namespace pcid::cli {

int CompareMain(const Args& args) {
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

}  // namespace pcid::cli
