#include "stats/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace pcid::stats {
namespace {

void RejectNaN(std::span<const double> values, const char* what) {
  for (double v : values) {
    if (std::isnan(v)) throw std::invalid_argument(std::string(what) + ": NaN score");
  }
}

struct Labeled {
  double score;
  bool positive;
};

std::vector<Labeled> Pool(std::span<const double> positives, std::span<const double> negatives) {
  std::vector<Labeled> rows;
  rows.reserve(positives.size() + negatives.size());
  for (double s : positives) rows.push_back({s, true});
  for (double s : negatives) rows.push_back({s, false});
  return rows;
}

void CheckLevel(double level, const char* what) {
  if (!(level >= 0.0 && level <= 1.0)) {
    throw std::invalid_argument(std::string(what) + ": level not in [0,1]");
  }
}

}  // namespace

std::vector<TieGroup> TieGroups(std::span<const double> positives,
                                std::span<const double> negatives, const char* caller) {
  RejectNaN(positives, caller);
  RejectNaN(negatives, caller);
  std::vector<Labeled> rows = Pool(positives, negatives);
  std::sort(rows.begin(), rows.end(),
            [](const Labeled& x, const Labeled& y) { return x.score > y.score; });
  std::vector<TieGroup> groups;
  for (std::size_t i = 0; i < rows.size();) {
    TieGroup g{rows[i].score, 0.0, 0.0};
    for (; i < rows.size() && rows[i].score == g.score; ++i) {
      (rows[i].positive ? g.positives : g.negatives) += 1.0;
    }
    groups.push_back(g);
  }
  return groups;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// RocAuc's rank-sum form over the groups (P, Q > 0).
double AucOfGroups(const std::vector<TieGroup>& groups, double p, double q) {
  // Sum of mid-ranks (1-based, ascending scores) of positives; a tie group spanning ranks
  // [i+1, j] gets (i+1+j)/2. The groups are taken from the lowest score up.
  double rank_sum = 0.0;
  std::size_t i = 0;
  for (auto g = groups.rbegin(); g != groups.rend(); ++g) {
    const std::size_t j = i + static_cast<std::size_t>(g->positives + g->negatives);
    const double mid_rank = 0.5 * (static_cast<double>(i + 1) + static_cast<double>(j));
    rank_sum += mid_rank * g->positives;
    i = j;
  }
  return (rank_sum - p * (p + 1.0) / 2.0) / (p * q);
}

// AveragePrecision's step sum over groups taken from `begin` to `end`, counting as retrieved
// the rows of the class `Retrieved` (&TieGroup::positives; &TieGroup::negatives with the groups
// in increasing order is AUPR-In). `total` > 0 is that class's row count.
template <typename It>
double StepSum(It begin, It end, double TieGroup::*retrieved, double TieGroup::*other,
               double total) {
  double tp = 0.0, fp = 0.0, prev_recall = 0.0, ap = 0.0;
  for (It g = begin; g != end; ++g) {
    tp += (*g).*retrieved;
    fp += (*g).*other;
    const double recall = tp / total;
    const double precision = tp / (tp + fp);
    ap += (recall - prev_recall) * precision;
    prev_recall = recall;
  }
  return ap;
}

std::vector<std::pair<double, double>> CurveOfGroups(const std::vector<TieGroup>& groups, double p,
                                                     double q) {
  std::vector<std::pair<double, double>> curve = {{0.0, 0.0}};
  curve.reserve(groups.size() + 1);
  double tp = 0, fp = 0;
  for (const TieGroup& g : groups) {
    tp += g.positives;
    fp += g.negatives;
    curve.emplace_back(fp / q, tp / p);
  }
  return curve;
}

// The operating points of a curve (FprAtTpr, TprAtFpr, DetectionError in metrics.h).
double FprAtTprOfCurve(const std::vector<std::pair<double, double>>& curve, double tpr_level) {
  // The curve ends at (1, 1), so some point reaches any level in [0, 1].
  for (const auto& [fpr, tpr] : curve) {
    if (tpr >= tpr_level) return fpr;
  }
  return 1.0;
}

double TprAtFprOfCurve(const std::vector<std::pair<double, double>>& curve, double fpr_level) {
  double best = 0.0;  // (0, 0) is on the curve and fpr_level >= 0
  for (const auto& [fpr, tpr] : curve) {
    if (fpr <= fpr_level) best = std::max(best, tpr);
  }
  return best;
}

double DetectionErrorOfCurve(const std::vector<std::pair<double, double>>& curve) {
  double best = 0.5;  // (0, 0) and (1, 1)
  for (const auto& [fpr, tpr] : curve) best = std::min(best, 0.5 * (fpr + (1.0 - tpr)));
  return best;
}

double Count(std::span<const double> rows) { return static_cast<double>(rows.size()); }

}  // namespace

double RocAuc(std::span<const double> positives, std::span<const double> negatives) {
  const std::vector<TieGroup> groups = TieGroups(positives, negatives, "RocAuc");
  if (positives.empty() || negatives.empty()) return kNaN;
  return AucOfGroups(groups, Count(positives), Count(negatives));
}

double AveragePrecision(std::span<const double> positives, std::span<const double> negatives) {
  const std::vector<TieGroup> groups = TieGroups(positives, negatives, "AveragePrecision");
  if (positives.empty()) return kNaN;
  return StepSum(groups.begin(), groups.end(), &TieGroup::positives, &TieGroup::negatives,
                 Count(positives));
}

std::vector<std::pair<double, double>> RocCurve(std::span<const double> positives,
                                                std::span<const double> negatives) {
  const std::vector<TieGroup> groups = TieGroups(positives, negatives, "RocCurve");
  if (positives.empty() || negatives.empty()) return {{0.0, 0.0}};
  return CurveOfGroups(groups, Count(positives), Count(negatives));
}

double FprAtTpr(std::span<const double> positives, std::span<const double> negatives,
                double tpr_level) {
  RejectNaN(positives, "FprAtTpr");
  RejectNaN(negatives, "FprAtTpr");
  CheckLevel(tpr_level, "FprAtTpr");
  if (positives.empty() || negatives.empty()) return kNaN;
  return FprAtTprOfCurve(RocCurve(positives, negatives), tpr_level);
}

double TprAtFpr(std::span<const double> positives, std::span<const double> negatives,
                double fpr_level) {
  RejectNaN(positives, "TprAtFpr");
  RejectNaN(negatives, "TprAtFpr");
  CheckLevel(fpr_level, "TprAtFpr");
  if (positives.empty() || negatives.empty()) return kNaN;
  return TprAtFprOfCurve(RocCurve(positives, negatives), fpr_level);
}

// AveragePrecision(-negatives, -positives): negating reverses the groups' order and keeps them
// whole (x == y exactly when -x == -y), so the step sum runs over the same groups backwards.
double AuprIn(std::span<const double> positives, std::span<const double> negatives) {
  const std::vector<TieGroup> groups = TieGroups(positives, negatives, "AuprIn");
  if (negatives.empty()) return kNaN;
  return StepSum(groups.rbegin(), groups.rend(), &TieGroup::negatives, &TieGroup::positives,
                 Count(negatives));
}

double DetectionError(std::span<const double> positives, std::span<const double> negatives) {
  RejectNaN(positives, "DetectionError");
  RejectNaN(negatives, "DetectionError");
  if (positives.empty() || negatives.empty()) return kNaN;
  return DetectionErrorOfCurve(RocCurve(positives, negatives));
}

DetectionMetrics DetectionMetricsOf(std::span<const double> positives,
                                    std::span<const double> negatives, double tpr_level,
                                    double fpr_level) {
  CheckLevel(tpr_level, "DetectionMetricsOf");
  CheckLevel(fpr_level, "DetectionMetricsOf");
  const std::vector<TieGroup> groups = TieGroups(positives, negatives, "DetectionMetricsOf");
  const double p = Count(positives), q = Count(negatives);
  DetectionMetrics m{kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};
  if (p > 0)
    m.ap = StepSum(groups.begin(), groups.end(), &TieGroup::positives, &TieGroup::negatives, p);
  if (q > 0)
    m.aupr_in =
        StepSum(groups.rbegin(), groups.rend(), &TieGroup::negatives, &TieGroup::positives, q);
  if (p > 0 && q > 0) {
    m.auc = AucOfGroups(groups, p, q);
    const std::vector<std::pair<double, double>> curve = CurveOfGroups(groups, p, q);
    m.fpr_at_tpr = FprAtTprOfCurve(curve, tpr_level);
    m.tpr_at_fpr = TprAtFprOfCurve(curve, fpr_level);
    m.detection_error = DetectionErrorOfCurve(curve);
  }
  return m;
}

double QuantileLinear(std::vector<double> values, double alpha) {
  if (values.empty()) throw std::invalid_argument("QuantileLinear: empty sample");
  if (!(alpha >= 0.0 && alpha <= 1.0))
    throw std::invalid_argument("QuantileLinear: alpha not in [0,1]");
  RejectNaN(values, "QuantileLinear");
  const double h = alpha * static_cast<double>(values.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  const double frac = h - static_cast<double>(lo);
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(lo), values.end());
  const double x_lo = values[lo];
  if (lo + 1 >= values.size() || frac == 0.0) return x_lo;
  const double x_hi =
      *std::min_element(values.begin() + static_cast<std::ptrdiff_t>(lo) + 1, values.end());
  return x_lo + frac * (x_hi - x_lo);
}

double OrderStatistic(std::vector<double> values, std::size_t k) {
  if (k < 1 || k > values.size()) throw std::invalid_argument("OrderStatistic: k out of range");
  RejectNaN(values, "OrderStatistic");
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k - 1),
                   values.end());
  return values[k - 1];
}

}  // namespace pcid::stats
