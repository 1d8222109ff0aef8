// Ranking metrics and quantiles used by pcid. This module knows nothing of robots or PushT: a
// score is a double, a label says whether a row is a positive (perturbed) or a negative (nominal).
#pragma once

#include <span>
#include <vector>

namespace pcid::stats {

// Mann-Whitney estimate of the area under the ROC curve.
//
// Definition (paper eq. 17): with P positive scores d+_p and Q negative scores d-_q,
//   AUC = (1 / PQ) * sum_p sum_q c_pq,  c_pq = 1 if d+_p > d-_q, 1/2 if equal, 0 otherwise.
// Ties between a positive and a negative get half credit; ties within a class do not matter.
// Computed in O(n log n) from mid-ranks of the pooled sample (the Wilcoxon rank-sum form),
//   AUC = (sum of positive mid-ranks - P(P+1)/2) / (PQ),
// which equals the pairwise definition exactly (up to floating-point rounding of the sum).
// Not defined when P = 0 or Q = 0: returns NaN then. NaN scores are rejected
// (std::invalid_argument). This is the empirical AUC of the given rows; it is not a smoothed or
// binormal ROC area.
double RocAuc(std::span<const double> positives, std::span<const double> negatives);

// Average precision, scikit-learn's `average_precision_score` definition.
//
//   AP = sum_n (R_n - R_{n-1}) P_n
// over the distinct score thresholds taken in decreasing order, where P_n and R_n are precision and
// recall when every row with score >= the n-th threshold is called positive (R_0 = 0). Rows with
// equal scores form one threshold: they enter together, so ties are neither broken by order nor
// interpolated. This is the non-interpolated step sum; it is NOT the trapezoidal area under the
// precision-recall curve, and not the 11-point interpolated AP. Its chance level is the prevalence
// P / (P + Q), not 1/2. Returns NaN when P = 0. NaN scores are rejected (std::invalid_argument).
double AveragePrecision(std::span<const double> positives, std::span<const double> negatives);

// The empirical ROC curve: (false-positive rate, true-positive rate) at every distinct threshold,
// from (0, 0) to (1, 1), tied scores entering together (a diagonal step). Its trapezoidal area
// equals RocAuc.
std::vector<std::pair<double, double>> RocCurve(std::span<const double> positives,
                                                std::span<const double> negatives);

// Empirical alpha-quantile with linear interpolation between order statistics (numpy's default
// "linear" method, type 7 of Hyndman and Fan): with x_(0) <= ... <= x_(n-1) and h = alpha (n - 1),
//   Q = x_(floor h) + (h - floor h) (x_(floor h + 1) - x_(floor h)).
// alpha must lie in [0, 1] and the sample must be non-empty and free of NaN
// (std::invalid_argument). The input is taken by value and partially sorted (O(n) average,
// std::nth_element).
double QuantileLinear(std::vector<double> values, double alpha);

// The k-th smallest value (1-based) of a sample, k in [1, n]. Used for calibration-quantile
// thresholds tau = d_(k).
double OrderStatistic(std::vector<double> values, std::size_t k);

}  // namespace pcid::stats
