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

void Spread(const std::vector<double>& v, double& mean, double& sd, double& lo, double& hi) {
  std::vector<double> f;
  for (double x : v) {
    if (std::isfinite(x)) f.push_back(x);
  }
  mean = sd = lo = hi = std::nan("");
  if (f.empty()) return;
  mean = 0;
  for (double x : f) mean += x / double(f.size());
  if (f.size() > 1) {
    double ss = 0;
    for (double x : f) ss += (x - mean) * (x - mean);
    sd = std::sqrt(ss / double(f.size() - 1));
  }
  lo = *std::min_element(f.begin(), f.end());
  hi = *std::max_element(f.begin(), f.end());
}

void RerunDifferences(db::Database& db, std::int64_t run, const std::vector<std::string>& channels,
                      const CompareOptions& o, std::ostringstream& out) {
  const std::map<std::int64_t, std::int32_t> cluster_of = db::TestEpisodeIndex(db, run);
  const auto C = static_cast<std::int32_t>(cluster_of.size());
  const std::vector<std::string> families = db::PerturbedFamilies(db, run);
  const std::vector<double> rhos = db::PerturbedRhos(db, run);
  out << "\n## Run " << run << " (rerun protocol): paired differences across rho\n\n"
      << "delta AUC = AUC(cell at rho_b) - AUC(cell at rho_a), both cells against the same "
      << "nominal rows; " << F(100 * o.level, "%.0f") << " % cluster-bootstrap interval over test "
      << "episodes (" << o.replicates << " replicates); 'paired mean' is the mean over base "
      << "windows of score(rho_b) - score(rho_a).\n\n"
      << "| family | rho_a -> rho_b | channel | delta AUC | interval | paired mean |\n"
      << "|---|---|---|---|---|---|\n";
  for (const std::string& ch : channels) {
    // Negatives, and each cell's rows keyed by base window.
    std::vector<double> neg;
    std::vector<std::int32_t> neg_cluster;
    std::map<std::pair<std::string, double>,
             std::map<std::int64_t, std::pair<double, std::int32_t>>>
        cells;
    const std::vector<db::LabeledScore> rows = db::LabeledScores(db, run, ch);
    for (const db::LabeledScore& r : rows) {
      const auto it = cluster_of.find(r.episode);
      if (it == cluster_of.end()) continue;
      if (r.role == db::role::kNominal) {
        neg.push_back(r.value);
        neg_cluster.push_back(it->second);
      } else {
        cells[{r.family, r.rho}][r.base_window_id] = {r.value, it->second};
      }
    }
    if (rows.empty()) continue;
    for (const std::string& fam : families) {
      for (std::size_t k = 0; k + 1 < rhos.size(); ++k) {
        const auto& a = cells[{fam, rhos[k]}];
        const auto& b = cells[{fam, rhos[k + 1]}];
        // Rows: negatives, cell a's positives, cell b's positives; one ranked view per cell.
        auto ranked = [&](const std::map<std::int64_t, std::pair<double, std::int32_t>>& cell) {
          std::vector<double> s(neg);
          std::vector<std::uint8_t> pos(neg.size(), 0);
          std::vector<std::int32_t> cl(neg_cluster);
          for (const auto& [base, v] : cell) {
            s.push_back(v.first);
            pos.push_back(1);
            cl.push_back(v.second);
          }
          return stats::RankedScores(s, pos, cl, C);
        };
        const stats::RankedScores ra = ranked(a), rb = ranked(b);
        const stats::RankedScores* both[] = {&ra, &rb};
        stats::BootstrapOptions bo;
        bo.replicates = o.replicates;
        bo.seed = o.seed;
        bo.num_threads = o.num_threads;
        std::vector<std::vector<double>> auc, ap;
        stats::ClusterBootstrap(both, bo, auc, ap);
        std::vector<double> diff(auc[0].size());
        for (std::size_t r = 0; r < diff.size(); ++r) diff[r] = auc[1][r] - auc[0][r];
        const std::vector<double> ones(static_cast<std::size_t>(C), 1.0);
        const double est = rb.Evaluate(ones).auc - ra.Evaluate(ones).auc;
        const stats::Interval iv = stats::PercentileInterval(diff, o.level);
        double paired = 0;
        int n = 0;
        for (const auto& [base, v] : a) {
          const auto jt = b.find(base);
          if (jt == b.end()) continue;
          paired += jt->second.first - v.first;
          ++n;
        }
        out << "| " << fam << " | " << F(rhos[k], "%g") << " -> " << F(rhos[k + 1], "%g") << " | "
            << ch << " | " << F(est) << " | [" << F(iv.lower) << ", " << F(iv.upper) << "] | "
            << F(n ? paired / n : std::nan(""), "%.4g") << " |\n";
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
      double mean, sd, lo, hi;
      Spread(v, mean, sd, lo, hi);
      out << " " << F(mean) << " | " << F(sd) << " | " << F(lo) << " | " << F(hi) << " |\n";
    }
  }
  for (std::int64_t r : rerun) RerunDifferences(db, r, channels, o, out);
  return out.str();
}

}  // namespace pcid::reports
