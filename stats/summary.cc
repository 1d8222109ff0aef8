#include "stats/summary.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace pcid::stats {

Summary Summarize(std::span<const double> x) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> f;
  f.reserve(x.size());
  for (double v : x) {
    if (std::isfinite(v)) f.push_back(v);
  }
  Summary s{f.size(), kNaN, kNaN, kNaN, kNaN};
  if (f.empty()) return s;
  s.mean = 0.0;
  for (double v : f) s.mean += v;
  s.mean /= double(f.size());
  if (f.size() > 1) {
    double ss = 0.0;
    for (double v : f) ss += (v - s.mean) * (v - s.mean);
    s.sd = std::sqrt(ss / double(f.size() - 1));
  }
  const auto [lo, hi] = std::minmax_element(f.begin(), f.end());
  s.min = *lo;
  s.max = *hi;
  return s;
}

}  // namespace pcid::stats

namespace pcid::stats {

std::vector<double> AverageRanks(std::span<const double> x) {
  std::vector<std::size_t> order(x.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<double> rank(x.size());
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i + 1;
    while (j < order.size() && x[order[j]] == x[order[i]]) ++j;
    const double average = 0.5 * static_cast<double>(i + 1 + j);  // ranks i + 1 .. j
    for (std::size_t k = i; k < j; ++k) rank[order[k]] = average;
    i = j;
  }
  return rank;
}

double SpearmanRho(std::span<const double> x, std::span<const double> y) {
  if (x.size() != y.size()) throw std::invalid_argument("SpearmanRho: x and y differ in size");
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  if (x.size() < 2) return kNaN;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isnan(x[i]) || std::isnan(y[i])) return kNaN;
  }
  const std::vector<double> r = AverageRanks(x), s = AverageRanks(y);
  const double mean = 0.5 * static_cast<double>(x.size() + 1);  // of either rank vector
  double rs = 0.0, rr = 0.0, ss = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    rs += (r[i] - mean) * (s[i] - mean);
    rr += (r[i] - mean) * (r[i] - mean);
    ss += (s[i] - mean) * (s[i] - mean);
  }
  if (rr == 0.0 || ss == 0.0) return kNaN;
  return rs / std::sqrt(rr * ss);
}

}  // namespace pcid::stats
