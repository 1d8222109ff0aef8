// SVG figures of a run, drawn from score rows and stored metrics (for the HTML report).
#pragma once

#include <string>
#include <vector>

#include "db/database.h"
#include "reports/report.h"

namespace pcid::reports {

// Score distributions per family with the threshold (paper figure 4), detection fraction by
// family and rho (figure 5), ROC curves of the main channels, rollout-RMSE bars.
std::vector<Figure> BuildFigures(db::Database& db, std::int64_t run,
                                 const std::string& trigger_score,
                                 const std::vector<std::string>& families,
                                 const std::vector<double>& rhos);

}  // namespace pcid::reports
