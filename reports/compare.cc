#include "reports/compare.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "db/queries.h"
#include "db/schema.h"
#include "reports/report.h"
#include "stats/bootstrap.h"
#include "stats/intervals.h"
#include "stats/metrics.h"
#include "stats/summary.h"

namespace pcid::reports {
namespace {

std::string F(double v, const char* fmt = "%.4f") {
  if (std::isnan(v)) return "n/a";
  char buf[48];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

double PooledMetric(db::Database& db, std::int64_t run, const std::string& ch,
                    std::string_view metric) {
  return db::Metric(db, run, ch, std::string(db::subset::kPooled), std::string(metric))
      .value_or(std::nan(""));
}

std::vector<std::string> ScoreChannels(db::Database& db, std::int64_t run) {
  std::vector<std::string> out;
  for (const db::ChannelRow& c : db::RunChannels(db, run)) {
    if (c.kind == "score") out.push_back(c.channel);
  }
  return out;
}

// One channel's rows of a rerun run: the nominal rows (negatives) and each (family, rho) cell's
// positives keyed by base window, each with its test episode's cluster index.
struct RerunRows {
  using Cell = std::map<std::int64_t, std::pair<double, std::int32_t>>;  // base -> (score, cluster)
  std::vector<double> neg;
  std::vector<std::int32_t> neg_cluster;
  std::map<std::pair<std::string, double>, Cell> cells;
  std::int32_t clusters = 0;
};

RerunRows ReadRerunRows(db::Database& db, std::int64_t run, const std::string& ch,
                        const std::map<std::int64_t, std::int32_t>& cluster_of) {
  RerunRows rows;
  rows.clusters = static_cast<std::int32_t>(cluster_of.size());
  for (const db::LabeledScore& r : db::LabeledScores(db, run, ch)) {
    const auto it = cluster_of.find(r.episode);
    if (it == cluster_of.end()) continue;
    if (r.role == db::role::kNominal) {
      rows.neg.push_back(r.value);
      rows.neg_cluster.push_back(it->second);
    } else {
      rows.cells[{r.family, r.rho}][r.base_window_id] = {r.value, it->second};
    }
  }
  return rows;
}

// The negatives and one cell's positives as one ranked view.
stats::RankedScores RankCell(const RerunRows& rows, const RerunRows::Cell& cell) {
  std::vector<double> s(rows.neg);
  std::vector<std::uint8_t> pos(rows.neg.size(), 0);
  std::vector<std::int32_t> cl(rows.neg_cluster);
  for (const auto& [base, v] : cell) {
    s.push_back(v.first);
    pos.push_back(1);
    cl.push_back(v.second);
  }
  return stats::RankedScores(s, pos, cl, rows.clusters);
}

// The mean over base windows present in both cells of score(b) - score(a); NaN if none.
double PairedMean(const RerunRows::Cell& a, const RerunRows::Cell& b) {
  double paired = 0;
  int n = 0;
  for (const auto& [base, v] : a) {
    const auto jt = b.find(base);
    if (jt == b.end()) continue;
    paired += jt->second.first - v.first;
    ++n;
  }
  return n ? paired / n : std::nan("");
}

void RerunDifferences(db::Database& db, std::int64_t run, const std::vector<std::string>& channels,
                      const CompareOptions& o, std::ostringstream& out) {
  const std::map<std::int64_t, std::int32_t> cluster_of = db::TestEpisodeIndex(db, run);
  const std::vector<std::string> families = db::PerturbedFamilies(db, run);
  const std::vector<double> rhos = db::PerturbedRhos(db, run);
  out << "\n## Run " << run << " (rerun protocol): paired differences across rho\n\n"
      << "delta AUC = AUC(cell at rho_b) - AUC(cell at rho_a), both cells against the same "
      << "nominal rows; " << F(100 * o.level, "%.0f") << " % cluster-bootstrap interval over test "
      << "episodes (" << o.replicates << " replicates); 'paired mean' is the mean over base "
      << "windows of score(rho_b) - score(rho_a).\n\n"
      << "| family | rho_a -> rho_b | channel | delta AUC | interval | paired mean |\n"
      << "|---|---|---|---|---|---|\n";
  stats::BootstrapOptions bo;
  bo.replicates = o.replicates;
  bo.seed = o.seed;
  bo.num_threads = o.num_threads;
  for (const std::string& ch : channels) {
    RerunRows rows = ReadRerunRows(db, run, ch, cluster_of);
    if (rows.neg.empty() && rows.cells.empty()) continue;
    for (const std::string& fam : families) {
      for (std::size_t k = 0; k + 1 < rhos.size(); ++k) {
        const RerunRows::Cell& a = rows.cells[{fam, rhos[k]}];
        const RerunRows::Cell& b = rows.cells[{fam, rhos[k + 1]}];
        const stats::PairedDifference d =
            stats::PairedAucDifference(RankCell(rows, a), RankCell(rows, b), bo, o.level);
        out << "| " << fam << " | " << F(rhos[k], "%g") << " -> " << F(rhos[k + 1], "%g") << " | "
            << ch << " | " << F(d.estimate) << " | [" << F(d.interval.lower) << ", "
            << F(d.interval.upper) << "] | " << F(PairedMean(a, b), "%.4g") << " |\n";
      }
    }
  }
}

}  // namespace

std::string CompareRuns(db::Database& db, const std::vector<std::int64_t>& runs_in,
                        const CompareOptions& o) {
  std::vector<std::int64_t> runs = runs_in;
  if (runs.empty()) runs = db::CompleteRuns(db);
  if (runs.empty()) throw std::runtime_error(db.path() + ": no complete runs to compare");
  const std::vector<std::string> channels =
      o.channels.empty() ? ScoreChannels(db, ResolveRun(db, runs.front())) : o.channels;
  std::ostringstream out;
  out << "# pcid compare: " << runs.size() << " run" << (runs.size() == 1 ? "" : "s") << "\n\n";
  out << "| run | protocol | seed | data | finished |\n|---|---|---|---|---|\n";
  std::vector<std::int64_t> rerun;
  for (std::int64_t r : runs) {
    ResolveRun(db, r);
    const db::RunRow run = *db::ReadRun(db, r);
    out << "| " << r << " | " << run.protocol << " | " << run.seed << " | " << run.data_source
        << " | " << run.finished_at << " |\n";
    if (run.protocol == db::protocol::kRerun) rerun.push_back(r);
  }
  for (const std::string_view metric : {db::metric::kAuc, db::metric::kAp}) {
    out << "\n## Pooled " << (metric == db::metric::kAuc ? "ROC AUC" : "AP")
        << " by run, with the spread across runs\n\n| channel |";
    for (std::int64_t r : runs) out << " run " << r << " |";
    out << " mean | std (n-1) | min | max |\n|---|";
    for (std::size_t i = 0; i < runs.size() + 4; ++i) out << "---|";
    out << "\n";
    for (const std::string& ch : channels) {
      std::vector<double> v;
      out << "| " << ch << " |";
      for (std::int64_t r : runs) {
        v.push_back(PooledMetric(db, r, ch, metric));
        out << " " << F(v.back()) << " |";
      }
      const stats::Summary spread = stats::Summarize(v);
      out << " " << F(spread.mean) << " | " << F(spread.sd) << " | " << F(spread.min) << " | "
          << F(spread.max) << " |\n";
    }
  }
  for (std::int64_t r : rerun) RerunDifferences(db, r, channels, o, out);
  return out.str();
}

}  // namespace pcid::reports
