// `pcid report`: a run's tables and figures, read from the database.
#include "reports/report.h"

#include <iostream>

#include "eval/cli/cli.h"

namespace pcid::cli {

int ReportMain(const Args& args) {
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

}  // namespace pcid::cli
