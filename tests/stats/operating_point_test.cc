// The operating-point metrics of the out-of-distribution literature (FprAtTpr, TprAtFpr, AuprIn,
// DetectionError) and their weighted forms in RankedScores::Evaluate: against plain brute-force
// definitions, against the rows duplicated by multiplicity, against hand-computed values, and
// against scikit-learn's roc_curve / average_precision_score.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "stats/bootstrap.h"
#include "stats/metrics.h"
#include "tests/common/test_util.h"

namespace pcid::stats {
namespace {

using Scores = std::vector<double>;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- Brute-force definitions, written independently of metrics.cc --------------------------

struct RatePoint {
  double fpr, tpr;
};

// Every candidate threshold t (the distinct scores and +inf, decreasing); a row is called
// positive when its score >= t.
std::vector<RatePoint> BruteRatePoints(const Scores& pos, const Scores& neg) {
  std::vector<double> thresholds = {kInf};
  thresholds.insert(thresholds.end(), pos.begin(), pos.end());
  thresholds.insert(thresholds.end(), neg.begin(), neg.end());
  std::sort(thresholds.rbegin(), thresholds.rend());
  thresholds.erase(std::unique(thresholds.begin(), thresholds.end()), thresholds.end());
  std::vector<RatePoint> points;
  for (double t : thresholds) {
    double tp = 0, fp = 0;
    for (double p : pos) tp += p >= t ? 1 : 0;
    for (double q : neg) fp += q >= t ? 1 : 0;
    points.push_back({fp / double(neg.size()), tp / double(pos.size())});
  }
  return points;
}

// The smallest FPR over thresholds whose TPR reaches the level.
double BruteFprAtTpr(const Scores& pos, const Scores& neg, double level) {
  double best = kInf;
  for (const RatePoint& p : BruteRatePoints(pos, neg)) {
    if (p.tpr >= level) best = std::min(best, p.fpr);
  }
  return best;
}

// The largest TPR over thresholds whose FPR stays within the level.
double BruteTprAtFpr(const Scores& pos, const Scores& neg, double level) {
  double best = -kInf;
  for (const RatePoint& p : BruteRatePoints(pos, neg)) {
    if (p.fpr <= level) best = std::max(best, p.tpr);
  }
  return best;
}

double BruteDetectionError(const Scores& pos, const Scores& neg) {
  double best = kInf;
  for (const RatePoint& p : BruteRatePoints(pos, neg)) {
    best = std::min(best, 0.5 * (p.fpr + (1.0 - p.tpr)));
  }
  return best;
}

// AP with the negatives as the class to retrieve: thresholds t are the distinct scores in
// increasing order, rows with score <= t called nominal; sum of (R_n - R_{n-1}) P_n.
double BruteAuprIn(const Scores& pos, const Scores& neg) {
  std::vector<double> thresholds(pos);
  thresholds.insert(thresholds.end(), neg.begin(), neg.end());
  std::sort(thresholds.begin(), thresholds.end());
  thresholds.erase(std::unique(thresholds.begin(), thresholds.end()), thresholds.end());
  double ap = 0, prev_recall = 0;
  for (double t : thresholds) {
    double hit = 0, miss = 0;  // negatives and positives called nominal
    for (double q : neg) hit += q <= t ? 1 : 0;
    for (double p : pos) miss += p <= t ? 1 : 0;
    const double recall = hit / double(neg.size());
    ap += (recall - prev_recall) * hit / (hit + miss);
    prev_recall = recall;
  }
  return ap;
}

// ---- Random tie-heavy data ------------------------------------------------------------------

// Class sizes: often the awkward ones (1, and sizes where 0.95 or 0.05 is hit exactly).
std::size_t RandomSize(std::mt19937_64& gen) {
  static constexpr std::size_t kSizes[] = {1, 1, 2, 3, 5, 19, 20, 21, 40, 60, 100};
  std::uniform_int_distribution<std::size_t> pick(0, std::size(kSizes) - 1), any(1, 50);
  return gen() % 2 ? kSizes[pick(gen)] : any(gen);
}

// Scores from a handful of values; positives lean high (max of two draws), negatives low.
double RandomScore(std::mt19937_64& gen, int levels, bool positive) {
  std::uniform_int_distribution<int> level(0, levels - 1);
  const int a = level(gen), b = level(gen);
  return 0.5 * (positive ? std::max(a, b) : std::min(a, b)) - 1.0;
}

struct Case {
  Scores pos, neg;
};

Case RandomCase(std::mt19937_64& gen) {
  const int levels = 1 + static_cast<int>(gen() % 6);
  Case c;
  c.pos.resize(RandomSize(gen));
  c.neg.resize(RandomSize(gen));
  for (double& s : c.pos) s = RandomScore(gen, levels, true);
  for (double& s : c.neg) s = RandomScore(gen, levels, false);
  return c;
}

void ExpectSame(double got, double want, const std::string& what) {
  if (std::isnan(want)) {
    EXPECT_TRUE(std::isnan(got)) << what << ": got " << got << ", want NaN";
  } else {
    EXPECT_NEAR(got, want, 1e-12) << what;
  }
}

// Bit-for-bit equality of every field (NaN equal to NaN).
void ExpectBitEqual(const RankedScores::Metrics& got, const RankedScores::Metrics& want,
                    const std::string& what) {
  const auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
  EXPECT_TRUE(same(got.auc, want.auc)) << what;
  EXPECT_TRUE(same(got.ap, want.ap)) << what;
  EXPECT_TRUE(same(got.fpr_at_95tpr, want.fpr_at_95tpr)) << what;
  EXPECT_TRUE(same(got.tpr_at_5fpr, want.tpr_at_5fpr)) << what;
  EXPECT_TRUE(same(got.aupr_in, want.aupr_in)) << what;
  EXPECT_TRUE(same(got.detection_error, want.detection_error)) << what;
}

const double kTprLevels[] = {0.95, 0.95, 0.9, 0.5, 0.75, 1.0, 0.0, 0.8};
const double kFprLevels[] = {0.05, 0.05, 0.1, 0.5, 0.25, 0.0, 1.0, 0.2};

// ---- 1. Brute force -------------------------------------------------------------------------

TEST(OperatingPoints, AgreeWithBruteForceOnTieHeavyData) {
  std::mt19937_64 gen(11);
  for (int trial = 0; trial < 600; ++trial) {
    const Case c = RandomCase(gen);
    const double tl = kTprLevels[trial % std::size(kTprLevels)];
    const double fl = kFprLevels[trial % std::size(kFprLevels)];
    const std::string at = "trial " + std::to_string(trial) +
                           " (P=" + std::to_string(c.pos.size()) +
                           ", Q=" + std::to_string(c.neg.size()) + ")";
    EXPECT_NEAR(FprAtTpr(c.pos, c.neg, tl), BruteFprAtTpr(c.pos, c.neg, tl), 1e-12) << at;
    EXPECT_NEAR(TprAtFpr(c.pos, c.neg, fl), BruteTprAtFpr(c.pos, c.neg, fl), 1e-12) << at;
    EXPECT_NEAR(FprAtTpr(c.pos, c.neg), BruteFprAtTpr(c.pos, c.neg, 0.95), 1e-12) << at;
    EXPECT_NEAR(TprAtFpr(c.pos, c.neg), BruteTprAtFpr(c.pos, c.neg, 0.05), 1e-12) << at;
    EXPECT_NEAR(AuprIn(c.pos, c.neg), BruteAuprIn(c.pos, c.neg), 1e-12) << at;
    EXPECT_NEAR(DetectionError(c.pos, c.neg), BruteDetectionError(c.pos, c.neg), 1e-12) << at;
    // The curve the metrics are read from is the brute-force one.
    const auto curve = RocCurve(c.pos, c.neg);
    const auto brute = BruteRatePoints(c.pos, c.neg);
    ASSERT_EQ(curve.size(), brute.size()) << at;
    for (std::size_t i = 0; i < curve.size(); ++i) {
      EXPECT_NEAR(curve[i].first, brute[i].fpr, 1e-12) << at;
      EXPECT_NEAR(curve[i].second, brute[i].tpr, 1e-12) << at;
    }
  }
}

// The metrics of one ranking equal each function's own, bit for bit (NaN where it is NaN), and
// AuprIn is AveragePrecision of the negated rows with the classes swapped, bit for bit.
TEST(OperatingPoints, OneRankingEqualsEachMetricBitForBit) {
  const auto same = [](double x, double y) {
    return (std::isnan(x) && std::isnan(y)) ||
           std::bit_cast<std::uint64_t>(x) == std::bit_cast<std::uint64_t>(y);
  };
  std::mt19937_64 gen(12);
  for (int trial = 0; trial < 600; ++trial) {
    Case c = RandomCase(gen);
    if (trial % 50 == 0) c.neg.clear();
    if (trial % 50 == 25) c.pos.clear();
    const double tl = kTprLevels[trial % std::size(kTprLevels)];
    const double fl = kFprLevels[trial % std::size(kFprLevels)];
    const std::string at = "trial " + std::to_string(trial);
    const DetectionMetrics d = DetectionMetricsOf(c.pos, c.neg, tl, fl);
    EXPECT_TRUE(same(d.auc, RocAuc(c.pos, c.neg))) << at;
    EXPECT_TRUE(same(d.ap, AveragePrecision(c.pos, c.neg))) << at;
    EXPECT_TRUE(same(d.fpr_at_tpr, FprAtTpr(c.pos, c.neg, tl))) << at;
    EXPECT_TRUE(same(d.tpr_at_fpr, TprAtFpr(c.pos, c.neg, fl))) << at;
    EXPECT_TRUE(same(d.aupr_in, AuprIn(c.pos, c.neg))) << at;
    EXPECT_TRUE(same(d.detection_error, DetectionError(c.pos, c.neg))) << at;
    Scores minus_pos = c.pos, minus_neg = c.neg;
    for (double& x : minus_pos) x = -x;
    for (double& x : minus_neg) x = -x;
    EXPECT_TRUE(same(AuprIn(c.pos, c.neg), AveragePrecision(minus_neg, minus_pos))) << at;
  }
  const Scores one = {1.0}, zero = {0.0}, nan = {std::nan("")};
  EXPECT_THROW(DetectionMetricsOf(one, zero, 1.5, 0.05), std::invalid_argument);
  EXPECT_THROW(DetectionMetricsOf(one, zero, 0.95, -0.1), std::invalid_argument);
  EXPECT_THROW(DetectionMetricsOf(one, nan, 0.95, 0.05), std::invalid_argument);
}

// ---- 2. Weighted = duplicated rows ----------------------------------------------------------

TEST(OperatingPoints, WeightedEvaluateEqualsRowsDuplicatedByMultiplicity) {
  std::mt19937_64 gen(12);
  int undefined = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const std::int32_t C = 1 + trial % 7;
    const std::size_t n = 1 + gen() % 60;
    const int levels = 1 + static_cast<int>(gen() % 6);
    const double prevalence = 0.1 + 0.8 * double(gen() % 9) / 8.0;
    Scores s(n);
    std::vector<std::uint8_t> pos(n);
    std::vector<std::int32_t> cl(n);
    for (std::size_t i = 0; i < n; ++i) {
      pos[i] = std::uniform_real_distribution<double>(0, 1)(gen) < prevalence;
      s[i] = RandomScore(gen, levels, pos[i]);
      cl[i] = static_cast<std::int32_t>(gen() % std::uint64_t(C));
    }
    std::vector<double> w(static_cast<std::size_t>(C));
    for (double& x : w) x = double(gen() % 4);  // 0..3, as bootstrap multiplicities
    OperatingPointLevels lv;
    lv.tpr = kTprLevels[trial % std::size(kTprLevels)];
    lv.fpr = kFprLevels[trial % std::size(kFprLevels)];

    Scores p, q;
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < int(w[static_cast<std::size_t>(cl[i])]); ++k) {
        (pos[i] ? p : q).push_back(s[i]);
      }
    }
    const RankedScores ranked(s, pos, cl, C);
    const RankedScores::Metrics m = ranked.Evaluate(w, lv);
    const std::string at = "trial " + std::to_string(trial) + " (P=" + std::to_string(p.size()) +
                           ", Q=" + std::to_string(q.size()) + ")";
    ExpectSame(m.auc, RocAuc(p, q), at + " auc");
    ExpectSame(m.ap, AveragePrecision(p, q), at + " ap");
    ExpectSame(m.fpr_at_95tpr, FprAtTpr(p, q, lv.tpr), at + " fpr_at_tpr");
    ExpectSame(m.tpr_at_5fpr, TprAtFpr(p, q, lv.fpr), at + " tpr_at_fpr");
    ExpectSame(m.aupr_in, AuprIn(p, q), at + " aupr_in");
    ExpectSame(m.detection_error, DetectionError(p, q), at + " detection_error");
    // The AUC/AP-only evaluation gives the same two values, bit for bit.
    const RankedScores::Metrics two = ranked.EvaluateAucAp(w);
    EXPECT_TRUE(two.auc == m.auc || (std::isnan(two.auc) && std::isnan(m.auc))) << at;
    EXPECT_TRUE(two.ap == m.ap || (std::isnan(two.ap) && std::isnan(m.ap))) << at;
    undefined += p.empty() || q.empty();
  }
  EXPECT_GT(undefined, 0) << "no case exercised an empty class";
}

TEST(OperatingPoints, BootstrapAndJackknifeCarryTheNewMetrics) {
  std::mt19937_64 gen(13);
  constexpr std::int32_t C = 9;
  Scores s;
  std::vector<std::uint8_t> pos;
  std::vector<std::int32_t> cl;
  for (int i = 0; i < 300; ++i) {
    pos.push_back(i % 3 != 0);
    s.push_back(RandomScore(gen, 8, pos.back()));
    cl.push_back((i / 2) % C);  // every cluster holds both classes
  }
  const RankedScores a(s, pos, cl, C);
  for (double& x : s) x = -x + 0.25 * double(gen() % 3);
  const RankedScores b(s, pos, cl, C);
  const RankedScores* ch[] = {&a, &b};
  BootstrapOptions o;
  o.replicates = 300;
  o.seed = 5;
  o.levels.tpr = 0.9;
  std::vector<std::vector<RankedScores::Metrics>> all, all1;
  ClusterBootstrap(ch, o, all);
  std::vector<std::vector<double>> auc, ap;
  ClusterBootstrap(ch, o, auc, ap);
  o.num_threads = 1;
  ClusterBootstrap(ch, o, all1);
  ASSERT_EQ(all.size(), 2u);
  std::vector<double> counts;
  for (std::size_t k = 0; k < 2; ++k) {
    ASSERT_EQ(all[k].size(), 300u);
    for (std::size_t r = 0; r < 300; ++r) {
      ReplicateCounts(o.seed, std::int64_t(r), C, counts);
      const RankedScores::Metrics m = ch[k]->Evaluate(counts, o.levels);
      const RankedScores::Metrics& got = all[k][r];
      ExpectBitEqual(got, m, "replicate " + std::to_string(r));
      ExpectBitEqual(all1[k][r], m, "one thread, replicate " + std::to_string(r));
      EXPECT_EQ(auc[k][r], m.auc);  // the auc/ap form: same replicates, same values
      EXPECT_EQ(ap[k][r], m.ap);
    }
  }
  std::vector<RankedScores::Metrics> jack;
  std::vector<double> jack_auc, jack_ap;
  ClusterJackknife(a, jack, o.levels);
  ClusterJackknife(a, jack_auc, jack_ap);
  ASSERT_EQ(jack.size(), std::size_t(C));
  for (std::int32_t c = 0; c < C; ++c) {
    std::vector<double> w(C, 1.0);
    w[std::size_t(c)] = 0.0;
    const RankedScores::Metrics m = a.Evaluate(w, o.levels);
    ExpectBitEqual(jack[std::size_t(c)], m, "jackknife " + std::to_string(c));
    EXPECT_EQ(jack_auc[std::size_t(c)], m.auc);
    EXPECT_EQ(jack_ap[std::size_t(c)], m.ap);
  }
  BootstrapOptions bad;
  bad.levels.fpr = 1.5;
  EXPECT_THROW(ClusterBootstrap(ch, bad, all), std::invalid_argument);
  EXPECT_THROW(a.Evaluate(std::vector<double>(C, 1.0), {-0.1, 0.05}), std::invalid_argument);
}

// ---- 3. Hand-computed cases -----------------------------------------------------------------

TEST(OperatingPoints, HandComputedNoTies) {
  // Scores desc: 0.9(+) 0.8(-) 0.7(+) 0.6(-). ROC points: (0,0) (0,.5) (.5,.5) (.5,1) (1,1).
  const Scores p = {0.9, 0.7}, n = {0.8, 0.6};
  EXPECT_DOUBLE_EQ(FprAtTpr(p, n), 0.5);       // first TPR >= .95 is (.5, 1)
  EXPECT_DOUBLE_EQ(FprAtTpr(p, n, 0.5), 0.0);  // (0, .5)
  EXPECT_DOUBLE_EQ(TprAtFpr(p, n), 0.5);       // (0, .5) is the last point with FPR <= .05
  EXPECT_DOUBLE_EQ(TprAtFpr(p, n, 0.5), 1.0);  // (.5, 1)
  // Nominal rows retrieved from the bottom: 0.6(-) 0.7(+) 0.8(-) 0.9(+): 1/2 * 1 + 1/2 * 2/3.
  EXPECT_DOUBLE_EQ(AuprIn(p, n), 0.5 + 0.5 * 2.0 / 3.0);
  // 0.5 (FPR + 1 - TPR): .5, .25, .5, .25, .5.
  EXPECT_DOUBLE_EQ(DetectionError(p, n), 0.25);
}

TEST(OperatingPoints, HandComputedTiesEnterTogether) {
  // Positives {2, 1}, negative {2}: the tie at 2 is one diagonal step (0,0) -> (1, .5), then
  // (1, 1). No threshold separates the tied rows, so TPR .5 costs FPR 1.
  const Scores p = {2, 1}, n = {2};
  EXPECT_DOUBLE_EQ(FprAtTpr(p, n), 1.0);
  EXPECT_DOUBLE_EQ(FprAtTpr(p, n, 0.5), 1.0);
  EXPECT_DOUBLE_EQ(TprAtFpr(p, n), 0.0);  // only (0, 0) has FPR <= .05
  EXPECT_DOUBLE_EQ(TprAtFpr(p, n, 1.0), 1.0);
  // Ascending thresholds: 1 calls {1(+)} nominal (precision 0, recall 0); 2 calls all (1/3, 1).
  EXPECT_DOUBLE_EQ(AuprIn(p, n), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(DetectionError(p, n), 0.5);  // .5, .75, .5
  // Everything in one tie group: the curve is (0,0) -> (1,1).
  EXPECT_DOUBLE_EQ(FprAtTpr(Scores{3, 3}, Scores{3}), 1.0);
  EXPECT_DOUBLE_EQ(TprAtFpr(Scores{3, 3}, Scores{3}, 0.99), 0.0);
  EXPECT_DOUBLE_EQ(AuprIn(Scores{3, 3}, Scores{3}), 1.0 / 3.0);  // prevalence of nominal rows
  EXPECT_DOUBLE_EQ(DetectionError(Scores{3, 3}, Scores{3}), 0.5);
}

TEST(OperatingPoints, HandComputedLevelHitExactly) {
  // P = 20: 19 positives at 10, one at 0; Q = 20: ten negatives at 5, ten at -1.
  // ROC points: (0,0) (0,.95) (.5,.95) (.5,1) (1,1). 19/20 is the double 0.95, so the level is
  // reached at (0, .95): FPR@95TPR = 0. (Interpolating as ood-metrics does, np.interp(0.95, tpr,
  // fpr) returns the FPR of the last point at TPR .95, 0.5.)
  Scores p(19, 10.0), n(10, 5.0);
  p.push_back(0.0);
  n.insert(n.end(), 10, -1.0);
  EXPECT_EQ(FprAtTpr(p, n), 0.0);
  EXPECT_EQ(TprAtFpr(p, n), 0.95);
  EXPECT_EQ(TprAtFpr(p, n, 0.5), 1.0);
  EXPECT_NEAR(DetectionError(p, n), 0.025, 1e-15);  // at (0, .95)
  // Ascending: -1 (10 nominal: P 1, R .5), 0 (one perturbed: R unchanged), 5 (P 20/21, R 1).
  EXPECT_DOUBLE_EQ(AuprIn(p, n), 0.5 + 0.5 * 20.0 / 21.0);
}

TEST(OperatingPoints, HandComputedNoInterpolation) {
  // P = 10: nine at 3, one at 1; Q = 10: four at 2, two at 1 (tied with the positive), four at 0.
  // ROC points: (0,0) (0,.9) (.4,.9) (.6,1) (1,1). The first point with TPR >= .95 is (.6, 1);
  // linear interpolation between (.4,.9) and (.6,1) would give .5 instead.
  Scores p(9, 3.0), n(4, 2.0);
  p.push_back(1.0);
  n.insert(n.end(), 2, 1.0);
  n.insert(n.end(), 4, 0.0);
  EXPECT_DOUBLE_EQ(FprAtTpr(p, n), 0.6);
  EXPECT_DOUBLE_EQ(FprAtTpr(p, n, 0.9), 0.0);
  EXPECT_DOUBLE_EQ(TprAtFpr(p, n, 0.5), 0.9);  // (.6, 1) exceeds .5; no interpolation to (.5,.95)
  EXPECT_NEAR(DetectionError(p, n), 0.05, 1e-15);  // at (0, .9)
}

TEST(OperatingPoints, EdgeCases) {
  const Scores none, one = {1.0}, two = {0.0, 2.0};
  for (const auto& [p, n] : {std::pair{none, one}, std::pair{one, none}, std::pair{none, none}}) {
    EXPECT_TRUE(std::isnan(FprAtTpr(p, n)));
    EXPECT_TRUE(std::isnan(TprAtFpr(p, n)));
    EXPECT_TRUE(std::isnan(DetectionError(p, n)));
  }
  // AuprIn needs nominal rows only, as AveragePrecision needs perturbed rows only.
  EXPECT_TRUE(std::isnan(AuprIn(one, none)));
  EXPECT_TRUE(std::isnan(AuprIn(none, none)));
  EXPECT_DOUBLE_EQ(AuprIn(none, two), 1.0);
  EXPECT_DOUBLE_EQ(AveragePrecision(two, none), 1.0);
  // One row per class.
  EXPECT_DOUBLE_EQ(FprAtTpr(Scores{2}, Scores{1}), 0.0);
  EXPECT_DOUBLE_EQ(FprAtTpr(Scores{1}, Scores{2}), 1.0);
  EXPECT_DOUBLE_EQ(TprAtFpr(Scores{1}, Scores{2}), 0.0);
  EXPECT_DOUBLE_EQ(DetectionError(Scores{2}, Scores{1}), 0.0);
  EXPECT_DOUBLE_EQ(DetectionError(Scores{1}, Scores{2}), 0.5);
  EXPECT_DOUBLE_EQ(AuprIn(Scores{2}, Scores{1}), 1.0);
  EXPECT_DOUBLE_EQ(AuprIn(Scores{1}, Scores{2}), 0.5);
  // Levels at the ends: TPR level 0 is met at (0, 0); FPR level 1 admits (1, 1).
  EXPECT_EQ(FprAtTpr(two, one, 0.0), 0.0);
  EXPECT_EQ(FprAtTpr(two, one, 1.0), 1.0);
  EXPECT_EQ(TprAtFpr(two, one, 1.0), 1.0);
  EXPECT_EQ(TprAtFpr(two, one, 0.0), 0.5);
  // NaN scores and levels outside [0, 1] are rejected.
  EXPECT_THROW(FprAtTpr(Scores{NAN}, one), std::invalid_argument);
  EXPECT_THROW(TprAtFpr(one, Scores{NAN}), std::invalid_argument);
  EXPECT_THROW(AuprIn(Scores{NAN}, one), std::invalid_argument);
  EXPECT_THROW(DetectionError(one, Scores{NAN}), std::invalid_argument);
  EXPECT_THROW(FprAtTpr(one, one, 1.01), std::invalid_argument);
  EXPECT_THROW(TprAtFpr(one, one, -0.01), std::invalid_argument);
  EXPECT_THROW(FprAtTpr(one, one, NAN), std::invalid_argument);
  // Weighted: a class with zero weight gives NaN where the metric needs it.
  const Scores s = {0.3, 0.1, 0.2};
  const std::vector<std::uint8_t> lab = {1, 0, 1};
  const std::vector<std::int32_t> cl = {0, 1, 0};
  const RankedScores r(s, lab, cl, 2);
  const auto no_neg = r.Evaluate(std::vector<double>{2.0, 0.0});
  EXPECT_DOUBLE_EQ(no_neg.ap, 1.0);
  EXPECT_TRUE(std::isnan(no_neg.auc) && std::isnan(no_neg.aupr_in) &&
              std::isnan(no_neg.fpr_at_95tpr) && std::isnan(no_neg.tpr_at_5fpr) &&
              std::isnan(no_neg.detection_error));
  const auto no_pos = r.Evaluate(std::vector<double>{0.0, 3.0});
  EXPECT_DOUBLE_EQ(no_pos.aupr_in, 1.0);
  EXPECT_TRUE(std::isnan(no_pos.auc) && std::isnan(no_pos.ap) && std::isnan(no_pos.fpr_at_95tpr) &&
              std::isnan(no_pos.tpr_at_5fpr) && std::isnan(no_pos.detection_error));
}

// ---- 4. scikit-learn ------------------------------------------------------------------------

struct SklearnCase {
  Scores pos, neg;
  double tpr_level = 0.95, fpr_level = 0.05;
  std::vector<RatePoint> roc;
  double ap = 0, ap_in = 0, fpr_at = 0, fpr_at_openood = 0, tpr_at = 0, det = 0;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The cases: one hand-made tie case, then random ones cycling through the levels.
std::vector<SklearnCase> MakeSklearnCases() {
  std::vector<SklearnCase> cases;
  {
    // Case 0: consecutive tie groups of identical composition (one positive and one negative
    // each), where roc_curve's default drop_intermediate=True, as OpenOOD calls it, drops the
    // point (.75, .75) that first reaches TPR .7, and OpenOOD's FPR@70TPR becomes 1.
    SklearnCase c;
    c.pos = {4, 3, 2, 1};
    c.neg = {4, 3, 2, 1};
    c.tpr_level = 0.7;
    cases.push_back(c);
  }
  std::mt19937_64 gen(14);
  for (int trial = 0; cases.size() < 300; ++trial) {
    const Case r = RandomCase(gen);
    SklearnCase c;
    c.pos = r.pos;
    c.neg = r.neg;
    c.tpr_level = kTprLevels[trial % std::size(kTprLevels)];
    c.fpr_level = kFprLevels[(trial / 3) % std::size(kFprLevels)];
    cases.push_back(c);
  }
  return cases;
}

// Writes the cases in the reference script's input format: per case its size and levels, its
// labels, its scores.
void WriteCases(const std::string& input, const std::vector<SklearnCase>& cases) {
  std::ofstream f(input);
  f << std::setprecision(17) << cases.size() << "\n";
  for (const SklearnCase& c : cases) {
    f << c.pos.size() + c.neg.size() << " " << c.tpr_level << " " << c.fpr_level << "\n";
    for (std::size_t i = 0; i < c.pos.size(); ++i) f << "1 ";
    for (std::size_t i = 0; i < c.neg.size(); ++i) f << "0 ";
    f << "\n";
    for (double x : c.pos) f << x << " ";
    for (double x : c.neg) f << x << " ";
    f << "\n";
  }
}

// Reads the script's curve and metrics of each case into it. ASSERT_* returns from here only.
void ReadSklearnOutput(const std::string& output, std::vector<SklearnCase>* cases) {
  std::ifstream f(output);
  std::string key;
  for (SklearnCase& c : *cases) {
    std::size_t k = 0;
    ASSERT_TRUE(f >> key >> k && key == "roc") << "unexpected output: " << key;
    c.roc.resize(k);
    for (RatePoint& p : c.roc) {
      std::string a, b;
      ASSERT_TRUE(f >> a >> b);
      p = {std::stod(a), std::stod(b)};
    }
    for (double* v : {&c.ap, &c.ap_in, &c.fpr_at, &c.fpr_at_openood, &c.tpr_at, &c.det}) {
      std::string value;
      ASSERT_TRUE(f >> key >> value);
      *v = std::stod(value);
    }
  }
}

// Our ROC curve is scikit-learn's, point for point. ASSERT_* returns from here only.
void ExpectCurveAgrees(const SklearnCase& c, const std::string& at) {
  const auto curve = RocCurve(c.pos, c.neg);
  ASSERT_EQ(curve.size(), c.roc.size()) << at;
  for (std::size_t i = 0; i < curve.size(); ++i) {
    EXPECT_NEAR(curve[i].first, c.roc[i].fpr, 1e-12) << at << " point " << i;
    EXPECT_NEAR(curve[i].second, c.roc[i].tpr, 1e-12) << at << " point " << i;
  }
}

// The weighted pass with unit weights (rows spread over three clusters) gives the operating
// points read off scikit-learn's curve and its average precisions.
void ExpectWeightedPassAgrees(const SklearnCase& c, double fpr_at, double tpr_at, double det,
                              const std::string& at) {
  Scores s(c.pos);
  s.insert(s.end(), c.neg.begin(), c.neg.end());
  std::vector<std::uint8_t> lab(s.size(), 0);
  std::fill(lab.begin(), lab.begin() + std::ptrdiff_t(c.pos.size()), 1);
  std::vector<std::int32_t> cl(s.size());
  for (std::size_t i = 0; i < cl.size(); ++i) cl[i] = std::int32_t(i % 3);
  const RankedScores ranked(s, lab, cl, 3);
  const auto m = ranked.Evaluate(std::vector<double>(3, 1.0), {c.tpr_level, c.fpr_level});
  EXPECT_NEAR(m.fpr_at_95tpr, fpr_at, 1e-12) << at;
  EXPECT_NEAR(m.tpr_at_5fpr, tpr_at, 1e-12) << at;
  EXPECT_NEAR(m.detection_error, det, 1e-12) << at;
  EXPECT_NEAR(m.ap, c.ap, 1e-12) << at;
  EXPECT_NEAR(m.aupr_in, c.ap_in, 1e-12) << at;
}

// Case `t` agrees with scikit-learn: the curve, the operating points read off it, the metrics
// and their weighted pass; counts in *openood_larger whether OpenOOD's FPR@TPR is larger.
// ASSERT_* returns from here only.
void ExpectAgreesWithSklearn(const SklearnCase& c, std::size_t t, int* openood_larger) {
  const std::string at = "case " + std::to_string(t) + " (P=" + std::to_string(c.pos.size()) +
                         ", Q=" + std::to_string(c.neg.size()) + ")";
  // The curve itself.
  ExpectCurveAgrees(c, at);
  if (::testing::Test::HasFatalFailure()) return;
  // The operating points read off scikit-learn's curve here in C++: fpr[argmax(tpr >= level)],
  // max(tpr[fpr <= level]), min(0.5 (fpr + 1 - tpr)).
  std::size_t first = 0;
  while (first < c.roc.size() && !(c.roc[first].tpr >= c.tpr_level)) ++first;
  ASSERT_LT(first, c.roc.size()) << at;
  double tpr_at = -kInf, det = kInf;
  for (const RatePoint& p : c.roc) {
    if (p.fpr <= c.fpr_level) tpr_at = std::max(tpr_at, p.tpr);
    det = std::min(det, 0.5 * (p.fpr + (1.0 - p.tpr)));
  }
  const double fpr_at = c.roc[first].fpr;
  EXPECT_NEAR(fpr_at, c.fpr_at, 1e-12) << at;  // the script's own argmax agrees
  EXPECT_NEAR(tpr_at, c.tpr_at, 1e-12) << at;
  EXPECT_NEAR(det, c.det, 1e-12) << at;
  EXPECT_NEAR(FprAtTpr(c.pos, c.neg, c.tpr_level), fpr_at, 1e-12) << at;
  EXPECT_NEAR(TprAtFpr(c.pos, c.neg, c.fpr_level), tpr_at, 1e-12) << at;
  EXPECT_NEAR(DetectionError(c.pos, c.neg), det, 1e-12) << at;
  EXPECT_NEAR(AveragePrecision(c.pos, c.neg), c.ap, 1e-12) << at;
  EXPECT_NEAR(AuprIn(c.pos, c.neg), c.ap_in, 1e-12) << at;
  ExpectWeightedPassAgrees(c, fpr_at, tpr_at, det, at);
  // OpenOOD's call (drop_intermediate=True) can only lose candidate points: never smaller.
  EXPECT_GE(c.fpr_at_openood, fpr_at - 1e-12) << at;
  *openood_larger += c.fpr_at_openood > fpr_at + 1e-12;
}

TEST(OperatingPoints, MatchScikitLearn) {
  const std::string python = PCID_PYTHON;
  if (!std::filesystem::exists(python)) {
    GTEST_SKIP() << python << " not found; the scikit-learn comparison needs it (configure with "
                 << "-DPCID_TEST_PYTHON=/path/to/python3); skipping";
  }
  const std::string probe = "\"" + python + "\" -c \"import numpy, sklearn\" > /dev/null 2>&1";
  if (std::system(probe.c_str()) != 0) {
    GTEST_SKIP() << python << " cannot import numpy and sklearn (Debian: apt-get install "
                 << "python3-sklearn); skipping the scikit-learn comparison";
  }
  const std::string script = std::string(PCID_SOURCE_DIR) + "/tests/stats/sklearn_roc_reference.py";
  ASSERT_TRUE(std::filesystem::exists(script)) << script;

  std::vector<SklearnCase> cases = MakeSklearnCases();
  const std::string dir = testing::MakeTempDir("pcid-sklearn");
  const std::string input = dir + "/cases.txt", output = dir + "/out.txt", err = dir + "/err.txt";
  WriteCases(input, cases);
  const std::string cmd = "\"" + python + "\" \"" + script + "\" \"" + input + "\" > \"" + output +
                          "\" 2> \"" + err + "\"";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd << "\n" << Slurp(err);
  ReadSklearnOutput(output, &cases);
  if (::testing::Test::HasFatalFailure()) return;

  int openood_larger = 0;
  for (std::size_t t = 0; t < cases.size(); ++t) {
    ExpectAgreesWithSklearn(cases[t], t, &openood_larger);
    if (::testing::Test::HasFatalFailure()) return;
  }
  EXPECT_DOUBLE_EQ(cases[0].fpr_at, 0.75);
  EXPECT_DOUBLE_EQ(cases[0].fpr_at_openood, 1.0);
  std::printf(
      "scikit-learn: %zu cases agree; OpenOOD's drop_intermediate=True curve gave a larger "
      "FPR@TPR in %d of them\n",
      cases.size(), openood_larger);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pcid::stats
