// Ranking metrics and quantiles used by pcid. This module knows nothing of robots or PushT: a
// score is a double, a label says whether a row is a positive (perturbed) or a negative (nominal).
#pragma once

#include <span>
#include <vector>

namespace pcid::stats {

// The curve core every ranking metric below is read off: the pooled rows grouped by tied score,
// in decreasing order of score, each group with its positive and negative counts -- the grouping
// scikit-learn's _binary_clf_curve makes. A threshold at a group's score calls that group and
// every group before it positive, so ties are never broken by row order. (The weighted bootstrap
// pass, RankedScores in stats/bootstrap.h, groups its sorted rows the same way once, at
// construction.) NaN scores are rejected (std::invalid_argument).
struct TieGroup {
  double score;
  double positives;  // rows of the group that are positives (a whole number)
  double negatives;
};
std::vector<TieGroup> TieGroups(std::span<const double> positives,
                                std::span<const double> negatives, const char* caller);

// Mann-Whitney estimate of the area under the ROC curve.
//
// Definition (paper eq. 19): with P positive scores d+_p and Q negative scores d-_q,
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

// --- Operating-point metrics of the out-of-distribution literature ------------------------------
//
// All four are read off the empirical ROC curve exactly as RocCurve builds it: the thresholds are
// the distinct scores in decreasing order, a row is called positive when its score is >= the
// threshold, and the curve's points are (FPR, TPR) = (#negatives called / Q, #positives called / P)
// at each threshold, preceded by (0, 0) (the threshold above every score) and ending at (1, 1).
// Rows with equal scores enter together as one point: a tie between a positive and a negative is
// a single diagonal step, never broken by row order and never split by interpolation. Rates are
// the doubles tp / P and fp / Q, compared with the level as doubles, as numpy does on scikit-
// learn's roc_curve output. These are the metrics of the given rows; the operating point is chosen
// on those same rows (an oracle threshold), so they are NOT the rates at a threshold calibrated on
// held-out nominal data (such as a calibration quantile tau = d_(k)).

// FPR at the first ROC point whose TPR >= tpr_level (default 0.95): "FPR@95TPR".
//
//   FprAtTpr = FPR_n*,  n* = min { n : TPR_n >= tpr_level },
// over the points n = 0 (0, 0), 1, ..., N (1, 1) above. Since FPR never decreases along the curve
// this is also the smallest FPR among points with TPR >= tpr_level. No interpolation: it is
// OpenOOD's `fpr_list[np.argmax(tpr_list >= tpr_th)]` over scikit-learn's roc_curve, on the full
// curve (drop_intermediate=False). OpenOOD calls roc_curve with the default drop_intermediate=True,
// which drops a point lying mid-way on a straight run of equal steps (consecutive tie groups of
// identical composition); if that point is the first to reach the level, OpenOOD reports the FPR
// of the run's far end instead, so on tie-heavy data it can be larger than this value. The
// `ood-metrics` package (tayden/ood-metrics, fpr_at_95_tpr) does NOT take the first point: it
// interpolates, np.interp(0.95, tpr, fpr) over the curve's points, which gives a value between
// the FPRs of the points on either side of the level when no point has TPR exactly at it (smaller
// than this value), and the FPR of the LAST of several points sharing TPR exactly at the level
// (larger than this value); so the two can differ either way. tpr_level must lie in [0, 1]
// (std::invalid_argument). Returns NaN when P = 0 or Q = 0. NaN scores are rejected
// (std::invalid_argument).
double FprAtTpr(std::span<const double> positives, std::span<const double> negatives,
                double tpr_level = 0.95);

// The largest TPR over ROC points whose FPR <= fpr_level (default 0.05): "TPR@5FPR".
//
//   TprAtFpr = max { TPR_n : FPR_n <= fpr_level },
// over the points above, (0, 0) included, so the value is at least 0. Since TPR never decreases
// along the curve this is the TPR of the last point with FPR <= fpr_level. A tie group that
// carries FPR across the level is taken whole or not at all; the TPR is NOT interpolated to
// FPR = fpr_level, and no randomized threshold is used. fpr_level must lie in [0, 1]
// (std::invalid_argument). Returns NaN when P = 0 or Q = 0. NaN scores are rejected
// (std::invalid_argument).
double TprAtFpr(std::span<const double> positives, std::span<const double> negatives,
                double fpr_level = 0.05);

// Average precision with the roles of the classes swapped: "AUPR-In".
//
//   AuprIn = AveragePrecision(-negatives, -positives),
// i.e. the same non-interpolated step sum sum_n (R_n - R_{n-1}) P_n as AveragePrecision, with the
// NEGATIVES (nominal rows) as the class to retrieve and lower scores ranked first; the thresholds
// are the distinct scores in increasing order, rows with score <= the threshold called nominal,
// tied scores one threshold. (AUPR-Out is AveragePrecision itself.) It is NOT the trapezoidal area
// under the precision-recall curve (OpenOOD and ood-metrics compute sklearn.metrics.auc over
// precision_recall_curve, which can differ), and it is not 1 - AveragePrecision. Its chance level
// is Q / (P + Q). Returns NaN when Q = 0, mirroring AveragePrecision's NaN at P = 0 (with P = 0 and
// Q > 0 it is 1). NaN scores are rejected (std::invalid_argument).
double AuprIn(std::span<const double> positives, std::span<const double> negatives);

// Minimum detection error over all thresholds, with equal class priors:
//
//   DetectionError = min_n 0.5 * (FPR_n + (1 - TPR_n)),
// over every ROC point above, (0, 0) and (1, 1) included (both give 0.5), so the value lies in
// [0, 0.5]; it equals 0.5 * (1 - max_n Youden J_n). Tie groups enter whole, as everywhere here. It
// is NOT weighted by the observed prevalence, and NOT restricted to points with TPR >= 0.95 (the
// `ood-metrics` package's detection_error takes the minimum over TPR >= 0.95 points only), and it
// is not evaluated on a uniform grid of thresholds (OpenOOD's `detection`). Returns NaN when P = 0
// or Q = 0. NaN scores are rejected (std::invalid_argument).
double DetectionError(std::span<const double> positives, std::span<const double> negatives);

// Every metric above of one sample from one ranking (TieGroups once, not once per metric):
// each field equals, bit for bit, the function of its name called on the same rows (fpr_at_tpr:
// FprAtTpr at tpr_level; tpr_at_fpr: TprAtFpr at fpr_level), NaN where that function returns
// NaN. Levels outside [0, 1] and NaN scores are rejected (std::invalid_argument).
struct DetectionMetrics {
  double auc, ap, fpr_at_tpr, tpr_at_fpr, aupr_in, detection_error;
};
DetectionMetrics DetectionMetricsOf(std::span<const double> positives,
                                    std::span<const double> negatives, double tpr_level,
                                    double fpr_level);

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
