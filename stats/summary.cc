#include "stats/summary.h"

#include <algorithm>
#include <cmath>
#include <limits>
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
