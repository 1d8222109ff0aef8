#include "reports/table_pictures.h"

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "db/proposals.h"
#include "db/queries.h"
#include "db/vocabulary.h"
#include "reports/svg.h"

namespace pcid::reports {
namespace {

using svg::TeePoints;

using Rows = std::vector<std::vector<double>>;

std::string Path(const Rows& states, double size) {
  std::ostringstream o;
  for (const std::vector<double>& r : states)
    o << size / 512.0 * r[0] << "," << size / 512.0 * r[1] << " ";
  return o.str();
}

struct Panel {
  std::string title;
  Rows proposed, simulated;
};

// windows.states are standardized (eq. 4): back to data units with the run's stored statistics.
void RestoreStates(db::Database& db, std::int64_t run_id, Rows& rows) {
  const double eps = db::Param(db, run_id, std::string(db::param::kEpsilon)).value_or(0.0);
  for (std::vector<double>& r : rows) {
    for (std::size_t j = 0; j < r.size(); ++j) {
      const std::string i = std::to_string(j);
      r[j] =
          r[j] * (db::Param(db, run_id, std::string(db::param::kStateStdPrefix) + i).value_or(1.0) +
                  eps) +
          db::Param(db, run_id, std::string(db::param::kStateMeanPrefix) + i).value_or(0.0);
    }
  }
}

std::vector<Panel> ReadPanels(db::Database& db, std::int64_t run_id) {
  db::Statement st = db.Prepare(
      "SELECT w.role, w.family, w.rho, w.source, w.states, s.states, "
      "(SELECT l.value FROM labeled_scores l WHERE l.run_id = w.run_id AND l.window_id = "
      "w.window_id AND l.channel = 'd_sim') "
      "FROM simulated_windows s JOIN windows w USING (window_id) WHERE w.run_id = ? "
      "ORDER BY w.window_id");
  st.Bind(1, run_id);
  std::vector<Panel> out;
  while (st.Step()) {
    std::ostringstream title;  // a stream: GCC 12 warns falsely on `" " + std::string` here
    title.precision(3);
    title << st.ColumnText(0);
    if (!st.ColumnIsNull(1)) title << ' ' << st.ColumnText(1) << " rho " << st.ColumnDouble(2);
    if (!st.ColumnIsNull(3)) title << ' ' << st.ColumnText(3);
    if (!st.ColumnIsNull(6)) title << ", d_sim " << st.ColumnDouble(6);
    out.push_back({title.str(), db::ParseMatrixJson(st.ColumnText(4), "proposed states"),
                   db::ParseMatrixJson(st.ColumnText(5), "simulated states")});
    RestoreStates(db, run_id, out.back().proposed);
  }
  return out;
}

void DrawPanel(std::ostringstream& o, const Panel& p, double x0, double y0, double size) {
  o << "<g transform='translate(" << x0 << "," << y0 << ")'>";
  o << "<rect width='" << size << "' height='" << size << "' fill='white' stroke='#999'/>";
  o << "<polygon points='" << TeePoints(256, 256, 0.785398163397448, size)
    << "' fill='#90ee90' fill-opacity='0.6'/>";
  const bool block = !p.proposed.empty() && p.proposed.front().size() >= 5;
  if (block) {
    const std::vector<double>&first = p.proposed.front(), &last = p.proposed.back(),
          &sim = p.simulated.back();
    o << "<polygon points='" << TeePoints(first[2], first[3], first[4], size)
      << "' fill='#bbb' fill-opacity='0.5'/>";
    o << "<polygon points='" << TeePoints(last[2], last[3], last[4], size)
      << "' fill='none' stroke='#d62728' stroke-width='1.5'/>";
    o << "<polygon points='" << TeePoints(sim[2], sim[3], sim[4], size)
      << "' fill='none' stroke='#1f77b4' stroke-width='1.5' stroke-dasharray='4,2'/>";
  }
  o << "<polyline points='" << Path(p.proposed, size)
    << "' fill='none' stroke='#d62728' stroke-width='1.5'/>";
  o << "<polyline points='" << Path(p.simulated, size)
    << "' fill='none' stroke='#1f77b4' stroke-width='1.5' stroke-dasharray='4,2'/>";
  o << "<text x='2' y='" << size + 13 << "' font-size='10'>" << p.title << "</text></g>";
}

}  // namespace

Figure TablePictures(db::Database& db, const RunFacts& facts) {
  const std::vector<Panel> panels = ReadPanels(db, facts.run_id);
  const double size = 200, gap = 30;
  const int per_row = 4;
  const int rows = int((panels.size() + per_row - 1) / per_row);
  std::ostringstream o;
  for (std::size_t k = 0; k < panels.size(); ++k) {
    DrawPanel(o, panels[k], 10 + double(k % per_row) * (size + gap),
              10 + double(k / per_row) * (size + gap), size);
  }
  const double width = 10 + per_row * (size + gap), height = 10 + rows * (size + gap);
  std::ostringstream svg;
  svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height
      << "' viewBox='0 0 " << width << " " << height << "' font-family='sans-serif'>" << o.str()
      << "</svg>";
  return {"table_pictures", "Proposals beside their simulation on PushT's table", svg.str(),
          "Each panel: the 512 x 512 table with the goal T (green), the proposal's pusher path "
          "(red) and the path PushT's physics gives its commands from the window's physical "
          "state (blue, dashed); with the T-block, the block at the first frame (grey), at the "
          "last proposed frame (red) and where the physics left it (blue, dashed). The first "
          "nominal window, each family's first window at its largest rho and each predictor's "
          "first forecast, from the simulated_windows table."};
}

}  // namespace pcid::reports
