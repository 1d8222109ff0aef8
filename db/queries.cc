#include "db/queries.h"

#include <cmath>

namespace pcid::db {

RolloutSummary RolloutStats(Database& db, std::int64_t run_id, const std::string& predictor) {
  Statement st = db.Prepare("SELECT rmse FROM rollouts WHERE run_id = ? AND predictor = ?");
  st.Bind(1, run_id).Bind(2, predictor);
  std::vector<double> v;
  while (st.Step()) v.push_back(st.ColumnDouble(0));
  RolloutSummary s;
  s.count = static_cast<std::int64_t>(v.size());
  s.mean = s.std = std::nan("");
  if (v.empty()) return s;
  s.mean = 0.0;
  for (double x : v) s.mean += x;
  s.mean /= double(v.size());
  if (v.size() > 1) {
    double ss = 0.0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.std = std::sqrt(ss / double(v.size() - 1));
  }
  return s;
}

std::map<std::int64_t, std::int32_t> TestEpisodeIndex(Database& db, std::int64_t run_id) {
  Statement st = db.Prepare(
      "SELECT episode FROM episodes WHERE run_id = ? AND split = 'test' ORDER BY episode");
  st.Bind(1, run_id);
  std::map<std::int64_t, std::int32_t> index;
  while (st.Step()) {
    const auto next = static_cast<std::int32_t>(index.size());
    index[st.ColumnInt(0)] = next;
  }
  return index;
}

std::vector<std::string> PerturbedFamilies(Database& db, std::int64_t run_id) {
  Statement st = db.Prepare(
      "SELECT family FROM windows WHERE run_id = ? AND role = 'perturbed' GROUP BY family "
      "ORDER BY MIN(window_id)");
  st.Bind(1, run_id);
  std::vector<std::string> out;
  while (st.Step()) out.push_back(st.ColumnText(0));
  return out;
}

std::vector<double> PerturbedRhos(Database& db, std::int64_t run_id) {
  Statement st = db.Prepare(
      "SELECT DISTINCT rho FROM windows WHERE run_id = ? AND role = 'perturbed' ORDER BY rho");
  st.Bind(1, run_id);
  std::vector<double> out;
  while (st.Step()) out.push_back(st.ColumnDouble(0));
  return out;
}

}  // namespace pcid::db
