// A sample's summary: count, mean, standard deviation and range, over its finite values.
#pragma once

#include <cstddef>
#include <span>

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
