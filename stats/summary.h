// A sample's summary: count, mean, standard deviation and range, over its finite values.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace pcid::stats {

struct Summary {
  std::size_t n = 0;  // finite values summarized
  double mean;        // (sum_i x_i) / n, the sum accumulated in order; NaN when n = 0
  double sd;          // sqrt(sum_i (x_i - mean)^2 / (n - 1)); NaN when n < 2
  double min, max;    // NaN when n = 0
};

// The summary of the finite values of `x` (NaN and infinities are left out, and counted in
// neither n nor any statistic). It is not a robust summary: one extreme value moves every field
// but n.
Summary Summarize(std::span<const double> x);

}  // namespace pcid::stats

namespace pcid::stats {

// Spearman's rank correlation of paired samples: Pearson's correlation of their ranks, tied
// values sharing their average rank (1-based):
//
//   rho = sum_i (R_i - Rbar)(S_i - Sbar) / sqrt(sum_i (R_i - Rbar)^2 sum_i (S_i - Sbar)^2)
//
// as scipy.stats.spearmanr computes it. NaN when n < 2, when either sample is constant, or when a
// value is NaN. x and y must have the same size (else std::invalid_argument). It measures
// monotone association only: it says nothing of how large the differences are, and over a few
// pairs (a handful of channels) its sampling spread is wide.
double SpearmanRho(std::span<const double> x, std::span<const double> y);

// The average ranks (1-based, ties averaged) of x, in x's order.
std::vector<double> AverageRanks(std::span<const double> x);

}  // namespace pcid::stats
