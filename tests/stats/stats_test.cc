#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "stats/metrics.h"
#include "stats/summary.h"

namespace pcid::stats {
namespace {

// The O(PQ) definition of the AUC, eq. 19.
double BruteAuc(const std::vector<double>& pos, const std::vector<double>& neg) {
  double s = 0;
  for (double p : pos) {
    for (double q : neg) s += p > q ? 1.0 : (p == q ? 0.5 : 0.0);
  }
  return s / (double(pos.size()) * double(neg.size()));
}

// AP by its definition: for every distinct threshold t (descending), precision and recall of
// {score >= t}, summed as (R_n - R_{n-1}) P_n.
double BruteAp(const std::vector<double>& pos, const std::vector<double>& neg) {
  std::vector<double> thresholds(pos);
  thresholds.insert(thresholds.end(), neg.begin(), neg.end());
  std::sort(thresholds.rbegin(), thresholds.rend());
  thresholds.erase(std::unique(thresholds.begin(), thresholds.end()), thresholds.end());
  double ap = 0, prev_r = 0;
  for (double t : thresholds) {
    double tp = 0, fp = 0;
    for (double p : pos) tp += p >= t;
    for (double q : neg) fp += q >= t;
    const double r = tp / double(pos.size());
    ap += (r - prev_r) * tp / (tp + fp);
    prev_r = r;
  }
  return ap;
}

TEST(RocAuc, HandComputed) {
  // Pairs (p, q): 3>1, 3>2, 3>2; 2>1, 2=2 (half), 2=2 (half) -> (3 + 1 + 0.5 + 0.5) / 6.
  EXPECT_DOUBLE_EQ(RocAuc(std::vector<double>{3, 2}, std::vector<double>{1, 2, 2}), 5.0 / 6.0);
  EXPECT_DOUBLE_EQ(RocAuc(std::vector<double>{1}, std::vector<double>{1}), 0.5);
  EXPECT_DOUBLE_EQ(RocAuc(std::vector<double>{0, 0}, std::vector<double>{1, 2}), 0.0);
  EXPECT_TRUE(std::isnan(RocAuc(std::vector<double>{}, std::vector<double>{1})));
  EXPECT_THROW(RocAuc(std::vector<double>{NAN}, std::vector<double>{1}), std::invalid_argument);
}

TEST(AveragePrecision, HandComputed) {
  // Scores desc: 0.9(+) 0.8(-) 0.7(+) 0.6(-): AP = 0.5*1 + 0.5*(2/3).
  EXPECT_DOUBLE_EQ(AveragePrecision(std::vector<double>{0.9, 0.7}, std::vector<double>{0.8, 0.6}),
                   0.5 + 0.5 * 2.0 / 3.0);
  // One tie group holding everything: a single threshold, AP = prevalence = 2/5.
  EXPECT_DOUBLE_EQ(AveragePrecision(std::vector<double>{1, 1}, std::vector<double>{1, 1, 1}), 0.4);
  // Tied positive and negative at the top form one threshold (precision 1/2), not a trapezoid:
  // thresholds 2 -> (R=1/2, P=1/2), 1 -> (R=1, P=2/3): AP = 1/4 + 1/3.
  EXPECT_DOUBLE_EQ(AveragePrecision(std::vector<double>{2, 1}, std::vector<double>{2}),
                   0.25 + 0.5 * 2.0 / 3.0);
}

TEST(Metrics, AgreeWithBruteForceOnRandomDataWithTies) {
  std::mt19937_64 gen(7);
  for (int trial = 0; trial < 200; ++trial) {
    std::uniform_int_distribution<int> size(1, 60), level(0, 1 + trial % 9);
    std::vector<double> pos(static_cast<std::size_t>(size(gen))),
        neg(static_cast<std::size_t>(size(gen)));
    for (double& x : pos) x = level(gen) + 0.5;  // few distinct values: many ties
    for (double& x : neg) x = level(gen);
    EXPECT_NEAR(RocAuc(pos, neg), BruteAuc(pos, neg), 1e-12) << "trial " << trial;
    EXPECT_NEAR(AveragePrecision(pos, neg), BruteAp(pos, neg), 1e-12) << "trial " << trial;
  }
}

TEST(QuantileLinear, MatchesNumpyLinear) {
  // numpy.quantile([1, 2, 3, 4, 10], q) with method="linear".
  const std::vector<double> x = {10, 1, 3, 2, 4};
  EXPECT_DOUBLE_EQ(QuantileLinear(x, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(QuantileLinear(x, 1.0), 10.0);
  EXPECT_DOUBLE_EQ(QuantileLinear(x, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(QuantileLinear(x, 0.9), 7.6);  // h = 3.6: 4 + 0.6 * 6
  EXPECT_DOUBLE_EQ(QuantileLinear(x, 0.995), 4.0 + 0.98 * 6.0);
  EXPECT_DOUBLE_EQ(QuantileLinear({5.0}, 0.3), 5.0);
  EXPECT_THROW(QuantileLinear({}, 0.5), std::invalid_argument);
  EXPECT_THROW(QuantileLinear({1.0}, 1.5), std::invalid_argument);
}

TEST(OrderStatistic, KthSmallest) {
  EXPECT_EQ(OrderStatistic({5, 1, 4, 2, 3}, 1), 1);
  EXPECT_EQ(OrderStatistic({5, 1, 4, 2, 3}, 4), 4);
  EXPECT_THROW(OrderStatistic({1, 2}, 3), std::invalid_argument);
}

TEST(Summarize, HandComputedAndNonFiniteValuesLeftOut) {
  const std::vector<double> x = {2.0, NAN, 4.0, INFINITY, 9.0};
  const Summary s = Summarize(x);
  EXPECT_EQ(s.n, 3u);
  EXPECT_EQ(s.mean, 5.0);                   // (2 + 4 + 9) / 3
  EXPECT_DOUBLE_EQ(s.sd, std::sqrt(13.0));  // (9 + 1 + 16) / 2
  EXPECT_EQ(s.min, 2.0);
  EXPECT_EQ(s.max, 9.0);
  // The mean is the in-order sum divided once by n, as a hand loop writes it.
  const std::vector<double> y = {0.1, 0.2, 0.3};
  EXPECT_EQ(Summarize(y).mean, (0.1 + 0.2 + 0.3) / 3.0);
  const Summary one = Summarize(std::vector<double>{7.0});
  EXPECT_EQ(one.mean, 7.0);
  EXPECT_TRUE(std::isnan(one.sd));
  EXPECT_TRUE(std::isnan(Summarize(std::vector<double>{NAN}).mean));
}

}  // namespace
}  // namespace pcid::stats

namespace pcid::stats {
namespace {

// Reference values from scipy.stats.spearmanr (scipy 1.10).
TEST(SpearmanRho, EqualsScipyWithTiesAndIsNanWhereUndefined) {
  const std::vector<double> x = {1, 2, 3, 4, 5}, y = {5, 6, 7, 8, 7};
  EXPECT_NEAR(SpearmanRho(x, y), 0.8207826816681233, 1e-15);
  const std::vector<double> a = {0.3, 0.1, 0.2, 0.2}, b = {1, 3, 2, 2};
  EXPECT_NEAR(SpearmanRho(a, b), -1.0, 1e-15);
  EXPECT_EQ(AverageRanks(a), (std::vector<double>{4, 1, 2.5, 2.5}));
  const std::vector<double> constant = {2, 2, 2, 2};
  EXPECT_TRUE(std::isnan(SpearmanRho(a, constant)));
  EXPECT_TRUE(std::isnan(SpearmanRho(std::vector<double>{1}, std::vector<double>{2})));
  EXPECT_THROW(SpearmanRho(x, a), std::invalid_argument);
}

}  // namespace
}  // namespace pcid::stats
