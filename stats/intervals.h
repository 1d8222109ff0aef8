// Confidence intervals: percentile and BCa bootstrap intervals, DeLong's AUC variance and paired
// test, and Wilson score intervals for proportions. Nothing here knows what a score means.
#pragma once

#include <span>
#include <vector>

namespace pcid::stats {

struct Interval {
  double lower = 0.0;
  double upper = 0.0;
  bool defined = false;  // false where the method does not apply (see each function)
};

// Standard normal CDF and quantile (Boost.Math).
double NormalCdf(double z);
double NormalQuantile(double p);

// Percentile interval: the linear-interpolation (1 - level)/2 and (1 + level)/2 quantiles of the
// replicate values, NaN replicates left out. Undefined with fewer than two finite replicates.
Interval PercentileInterval(std::span<const double> replicates, double level);

// Bias-corrected and accelerated interval (Efron 1987). Bias correction
//   z0 = Phi^-1((#{theta* < theta^} + #{theta* = theta^} / 2) / R),
// acceleration from leave-one-cluster-out jackknife estimates theta_(i):
//   a = sum (mean - theta_(i))^3 / (6 (sum (mean - theta_(i))^2)^(3/2)),
// endpoints the replicate quantiles at Phi(z0 + (z0 + z_q) / (1 - a (z0 + z_q))),
// q = (1 -+ level)/2. Undefined when every replicate lies on one side of the estimate (z0
// infinite), when the jackknife values are all equal or contain NaN, or when 1 - a (z0 + z_q)
// <= 0.
Interval BcaInterval(std::span<const double> replicates, double estimate,
                     std::span<const double> jackknife, double level);

// Wilson score interval for a proportion successes / n at the given level (iid trials assumed).
// Undefined for n = 0.
Interval WilsonInterval(double successes, double n, double level);

// DeLong, DeLong and Clarke-Pearson (1988): the AUC's variance from its structural components
//   V10_p = (1/Q) sum_q psi(X_p, Y_q),  V01_q = (1/P) sum_p psi(X_p, Y_q),
//   psi = 1 if X > Y, 1/2 if equal, 0 otherwise;  Var = S10 / P + S01 / Q
// with S10, S01 the sample variances (divisor P - 1, Q - 1), computed in O(n log n) from
// mid-ranks (Sun and Xu 2014), as R's pROC does. The interval is AUC -+ z sqrt(Var), clipped to
// [0, 1] like pROC's. It treats rows as independent: it ignores episode clustering.
struct DeLongResult {
  double auc = 0.0;
  double variance = 0.0;
  Interval interval;
};
DeLongResult DeLong(std::span<const double> positives, std::span<const double> negatives,
                    double level);

// Paired DeLong test of two AUCs computed on the same rows (positives and negatives in the same
// order for both scores): Var(A - B) = (S10_aa + S10_bb - 2 S10_ab) / P + (same for S01) / Q,
// z = (A - B) / sqrt(Var), two-sided p = 2 Phi(-|z|); interval (A - B) -+ z_level sqrt(Var).
struct PairedDeLongResult {
  double auc_a = 0.0, auc_b = 0.0;
  double difference = 0.0;
  double variance = 0.0;
  double z = 0.0;
  double p_value = 1.0;
  Interval interval;
};
PairedDeLongResult PairedDeLong(std::span<const double> positives_a,
                                std::span<const double> negatives_a,
                                std::span<const double> positives_b,
                                std::span<const double> negatives_b, double level);

}  // namespace pcid::stats
