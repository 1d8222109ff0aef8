// A time-varying functional conformal band for score series (the thresholds of FAIL-Detect, Xu et
// al., RSS 2025, and FIPER, NeurIPS 2025): fitted on the score series of nominal (successful)
// runs, it alarms a new series at the first time its score leaves the band, and a new nominal
// series exchangeable with the calibration ones leaves it with probability at most alpha.
//
// Split conformal, over whole series (one series = one episode, its scores in time order t = 0,
// 1, ...; series may differ in length):
//
//   fit half      mu_t, s_t = the mean and standard deviation at time t of the fit series that
//                 reach t (s_t floored at 1e-9 + 1e-6 max_t s_t; past the last t that two series
//                 reach, the last mu_t and s_t carry on)
//   calibration   R_i = max_t (x_{i,t} - mu_t) / s_t for each calibration series i (n of them)
//   quantile      q = R_(k), k = ceil((n + 1)(1 - alpha)), the k-th smallest; +inf when k > n
//   band          b_t = mu_t + q s_t; a series alarms at the first t with x_t > b_t
//
// Why it holds: a new nominal series' R is exchangeable with the calibration R_i (mu and s come
// from the other half), so P(R > R_(k)) <= 1 - k / (n + 1) <= alpha, and R > q is exactly "the
// series leaves the band somewhere". Ties resolve towards fewer alarms (x_t must exceed b_t).
// What it is not: a guarantee for series that are not exchangeable with the calibration ones
// (another policy, a shifted task), nor a bound on the alarm time, nor a per-time-step rate.
#pragma once

#include <limits>
#include <vector>

namespace pcid::stats {

struct ConformalBand {
  std::vector<double> mean, scale;  // mu_t, s_t, t = 0 .. T - 1 (T the longest fit series)
  double quantile = std::numeric_limits<double>::infinity();  // q
  double alpha = 0.1;
  int calibration_series = 0;  // n
  // b_t, with t past the fitted times taking the last one's.
  double Bound(std::size_t t) const;
};

// Fits the band; throws std::invalid_argument for alpha outside (0, 1), fewer than 2 fit series
// or no calibration series, or a series that is empty or holds a value that is not finite.
ConformalBand FitConformalBand(const std::vector<std::vector<double>>& fit,
                               const std::vector<std::vector<double>>& calibration, double alpha);

// The first t with series[t] > band.Bound(t), or -1 when the series stays inside.
int FirstExceedance(const ConformalBand& band, const std::vector<double>& series);

}  // namespace pcid::stats
