#include "stats/intervals.h"

#include <algorithm>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "stats/metrics.h"

namespace pcid::stats {
namespace {

const boost::math::normal_distribution<double> kStdNormal(0.0, 1.0);

std::vector<double> Finite(std::span<const double> v) {
  std::vector<double> out;
  out.reserve(v.size());
  for (double x : v) {
    if (std::isfinite(x)) out.push_back(x);
  }
  return out;
}

// For each v in `values`: the number of entries of the sorted pool below v, plus half of those
// equal to v (binary search, O(log n) each).
void CountBelowHalfTies(std::span<const double> values, const std::vector<double>& sorted_pool,
                        std::vector<double>& out) {
  out.resize(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    const auto lo = std::lower_bound(sorted_pool.begin(), sorted_pool.end(), values[i]);
    const auto hi = std::upper_bound(lo, sorted_pool.end(), values[i]);
    out[i] = static_cast<double>(lo - sorted_pool.begin()) + 0.5 * static_cast<double>(hi - lo);
  }
}

// Structural components: V10_p = (#neg < X_p + #neg == X_p / 2) / Q,
// V01_q = (#pos > Y_q + #pos == Y_q / 2) / P.
void Components(std::span<const double> pos, std::span<const double> neg, std::vector<double>& v10,
                std::vector<double>& v01) {
  std::vector<double> sorted_neg(neg.begin(), neg.end()), sorted_pos(pos.begin(), pos.end());
  std::sort(sorted_neg.begin(), sorted_neg.end());
  std::sort(sorted_pos.begin(), sorted_pos.end());
  CountBelowHalfTies(pos, sorted_neg, v10);  // "#neg below X_p" with ties half
  for (double& x : v10) x /= static_cast<double>(neg.size());
  CountBelowHalfTies(neg, sorted_pos, v01);  // "#pos below Y_q" with ties half
  for (double& x : v01) x = 1.0 - x / static_cast<double>(pos.size());
}

double Covariance(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n;
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - ma) * (b[i] - mb);
  return s / (n - 1.0);
}

}  // namespace

double NormalCdf(double z) { return boost::math::cdf(kStdNormal, z); }
double NormalQuantile(double p) { return boost::math::quantile(kStdNormal, p); }

Interval PercentileInterval(std::span<const double> replicates, double level) {
  std::vector<double> v = Finite(replicates);
  if (v.size() < 2) return {};
  return {QuantileLinear(v, (1.0 - level) / 2.0), QuantileLinear(v, (1.0 + level) / 2.0), true};
}

Interval BcaInterval(std::span<const double> replicates, double estimate,
                     std::span<const double> jackknife, double level) {
  const std::vector<double> v = Finite(replicates);
  if (v.size() < 2 || !std::isfinite(estimate) || jackknife.size() < 2) return {};
  double below = 0.0;
  for (double x : v) below += x < estimate ? 1.0 : (x == estimate ? 0.5 : 0.0);
  const double prop = below / static_cast<double>(v.size());
  if (prop <= 0.0 || prop >= 1.0) return {};
  const double z0 = NormalQuantile(prop);
  for (double j : jackknife) {
    if (!std::isfinite(j)) return {};
  }
  const double mean = std::accumulate(jackknife.begin(), jackknife.end(), 0.0) /
                      static_cast<double>(jackknife.size());
  double s2 = 0.0, s3 = 0.0;
  for (double j : jackknife) {
    const double d = mean - j;
    s2 += d * d;
    s3 += d * d * d;
  }
  if (s2 <= 0.0) return {};
  const double a = s3 / (6.0 * std::pow(s2, 1.5));
  Interval out{0, 0, true};
  for (int side = 0; side < 2; ++side) {
    const double zq = NormalQuantile(side == 0 ? (1.0 - level) / 2.0 : (1.0 + level) / 2.0);
    const double denom = 1.0 - a * (z0 + zq);
    if (denom <= 0.0) return {};
    const double alpha = NormalCdf(z0 + (z0 + zq) / denom);
    (side == 0 ? out.lower : out.upper) = QuantileLinear(v, std::clamp(alpha, 0.0, 1.0));
  }
  return out;
}

Interval WilsonInterval(double k, double n, double level) {
  if (n <= 0) return {};
  const double z = NormalQuantile((1.0 + level) / 2.0);
  const double p = k / n;
  const double z2 = z * z;
  const double center = (p + z2 / (2 * n)) / (1 + z2 / n);
  const double half = z * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n);
  return {std::max(0.0, center - half), std::min(1.0, center + half), true};
}

DeLongResult DeLong(std::span<const double> pos, std::span<const double> neg, double level) {
  DeLongResult r;
  if (pos.size() < 2 || neg.size() < 2) {
    r.auc = RocAuc(pos, neg);
    r.variance = std::numeric_limits<double>::quiet_NaN();
    return r;
  }
  std::vector<double> v10, v01;
  Components(pos, neg, v10, v01);
  r.auc = std::accumulate(v10.begin(), v10.end(), 0.0) / static_cast<double>(v10.size());
  r.variance = Covariance(v10, v10) / static_cast<double>(pos.size()) +
               Covariance(v01, v01) / static_cast<double>(neg.size());
  const double half = NormalQuantile((1.0 + level) / 2.0) * std::sqrt(r.variance);
  r.interval = {std::max(0.0, r.auc - half), std::min(1.0, r.auc + half), true};
  return r;
}

PairedDeLongResult PairedDeLong(std::span<const double> pos_a, std::span<const double> neg_a,
                                std::span<const double> pos_b, std::span<const double> neg_b,
                                double level) {
  if (pos_a.size() != pos_b.size() || neg_a.size() != neg_b.size()) {
    throw std::invalid_argument("PairedDeLong: both scores must be on the same rows");
  }
  PairedDeLongResult r;
  std::vector<double> a10, a01, b10, b01;
  Components(pos_a, neg_a, a10, a01);
  Components(pos_b, neg_b, b10, b01);
  const double P = static_cast<double>(pos_a.size()), Q = static_cast<double>(neg_a.size());
  r.auc_a = std::accumulate(a10.begin(), a10.end(), 0.0) / P;
  r.auc_b = std::accumulate(b10.begin(), b10.end(), 0.0) / P;
  r.difference = r.auc_a - r.auc_b;
  r.variance = (Covariance(a10, a10) + Covariance(b10, b10) - 2 * Covariance(a10, b10)) / P +
               (Covariance(a01, a01) + Covariance(b01, b01) - 2 * Covariance(a01, b01)) / Q;
  if (r.variance > 0) {
    r.z = r.difference / std::sqrt(r.variance);
    r.p_value = 2.0 * NormalCdf(-std::abs(r.z));  // the lower tail keeps tiny p-values
    const double half = NormalQuantile((1.0 + level) / 2.0) * std::sqrt(r.variance);
    r.interval = {r.difference - half, r.difference + half, true};
  } else {
    r.z = 0.0;
    r.p_value = r.difference == 0.0 ? 1.0 : 0.0;
  }
  return r;
}

}  // namespace pcid::stats
