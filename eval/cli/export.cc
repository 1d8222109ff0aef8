// `pcid export`: a run's proposals, for scoring with another monitor.
#include <chrono>
#include <filesystem>
#include <iostream>

#include "db/database.h"
#include "db/proposals.h"
#include "eval/cli/cli.h"
#include "reports/report.h"

namespace pcid::cli {

int ExportMain(const Args& args) {
  po::options_description opts(
      "pcid export --db FILE [--run ID] [--out DIR] [--format csv|npz|both]\n\n"
      "Writes every scored window of a run -- calibration windows included, so that a monitor\n"
      "of your own can calibrate its threshold on them -- with its states (K + 1 rows of d_z)\n"
      "and commands (K rows of d_a) back in data units, and what the window is: window_id,\n"
      "role, family, rho, episode, start, base_window_id, label (1 perturbed, 0 nominal, empty\n"
      "otherwise) and source. DIR/proposals_run<ID>.csv has one line per window (columns z_t_j,\n"
      "a_t_k); DIR/proposals_run<ID>.npz holds arrays of the same names, states (N, K+1, d_z)\n"
      "and commands (N, K, d_a), for numpy.load. Score them, then bring the scores back with\n"
      "pcid import-scores (window_id,score).\n\nOptions");
  std::string db = "results.sqlite", out = ".", format = "both";
  std::int64_t run = 0;
  opts.add_options()("help,h", "show this help")("db", po::value(&db), "results database")(
      "run", po::value(&run), "run id (default: the latest complete run)")(
      "out", po::value(&out), "output directory (default: .)")("format", po::value(&format),
                                                               "csv | npz | both (default both)");
  po::variables_map vm;
  if (!ParseOptions(args, opts, vm)) return 0;
  if (format != "csv" && format != "npz" && format != "both") {
    throw std::invalid_argument("--format: unknown format '" + format + "' (csv | npz | both)");
  }
  RequireDatabase(db);
  db::Database database(db, db::OpenMode::kReadOnly);
  run = reports::ResolveRun(database, run);
  const db::Proposals p = db::ReadProposals(database, run);
  std::filesystem::create_directories(out);
  const std::string stem =
      (std::filesystem::path(out) / ("proposals_run" + std::to_string(run))).string();
  if (format != "npz") {
    db::WriteProposalsCsv(p, stem + ".csv");
    std::cout << stem << ".csv\n";
  }
  if (format != "csv") {
    db::WriteProposalsNpz(p, stem + ".npz");
    std::cout << stem << ".npz\n";
  }
  std::clog << "pcid export: run " << run << ", " << p.rows.size() << " windows (K = " << p.horizon
            << ", d_z = " << p.state_dim << ", d_a = " << p.command_dim << ")\n";
  return 0;
}

}  // namespace pcid::cli
