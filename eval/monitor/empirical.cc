#include "eval/monitor/empirical.h"

#include <algorithm>
#include <cmath>

namespace pcid::eval {
namespace {

// Binomial weights of the forward difference (eq. 5):
//   Delta^p x_i = sum_l (-1)^(p-l) C(p,l) x_{i+l}.
constexpr double kWeights[4][4] = {{1, 0, 0, 0}, {-1, 1, 0, 0}, {1, -2, 1, 0}, {-1, 3, -3, 1}};

// ||Delta^p x_i||_2 at row i, summed term by term in l (a fixed order, so the value is the same
// bits whatever the dimension), as one expression: no temporary.
template <typename M>
double DifferenceNorm(const M& x, Eigen::Index i, int p) {
  const double* w = kWeights[p];
  switch (p) {
    case 1:
      return (w[0] * x.row(i) + w[1] * x.row(i + 1)).norm();
    case 2:
      return (w[0] * x.row(i) + w[1] * x.row(i + 1) + w[2] * x.row(i + 2)).norm();
    default:
      return (w[0] * x.row(i) + w[1] * x.row(i + 1) + w[2] * x.row(i + 2) + w[3] * x.row(i + 3))
          .norm();
  }
}

// ||Delta^p x_i||_2^2 at row i: the square of DifferenceNorm's norm before its square root, with
// the same operations in the same order (each coordinate's difference term by term in l, the
// squares summed coordinate by coordinate from the first).
template <typename M>
double SquaredDifference(const M& x, Eigen::Index i, int p) {
  const double* w = kWeights[p];
  double sum = 0.0;
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    double d = w[0] * x(i, c) + w[1] * x(i + 1, c);
    if (p >= 2) d = d + w[2] * x(i + 2, c);
    if (p >= 3) d = d + w[3] * x(i + 3, c);
    sum += d * d;
  }
  return sum;
}

// max_i ||Delta^p x_i||_2. The square root is taken once, of the largest square: a correctly
// rounded square root is monotone, so sqrt(max_i s_i) = max_i sqrt(s_i) bit for bit.
template <typename M>
double MaxDifferenceNorm(const M& x, int p) {
  double best = 0.0;
  for (Eigen::Index i = 0; i + p < x.rows(); ++i) best = std::max(best, SquaredDifference(x, i, p));
  return std::sqrt(best);
}

// r_pair = max_{i<j} ||z~_j - z~_i||_2 / ((j - i) c^z_1 + eta), gap by gap: the denominator is
// fixed for a gap j - i and the quotient is monotone in the squared distance, so each gap needs
// one square root and one division, of its largest squared distance (the same bits).
template <typename M>
double PairScore(const M& z, const ReferenceScales& s) {
  double pair = 0.0;
  const Eigen::Index n = z.rows();
  for (Eigen::Index gap = 1; gap < n; ++gap) {
    double best = 0.0;
    for (Eigen::Index i = 0; i + gap < n; ++i) {
      double sum = 0.0;
      for (Eigen::Index c = 0; c < z.cols(); ++c) {
        const double d = z(i + gap, c) - z(i, c);
        sum += d * d;
      }
      best = std::max(best, sum);
    }
    pair = std::max(pair, std::sqrt(best) / (static_cast<double>(gap) * s.cz[0] + s.eta));
  }
  return pair;
}

}  // namespace

void AppendDifferenceNorms(const Eigen::Ref<const Eigen::MatrixXd>& x, int p,
                           std::vector<double>& out) {
  for (Eigen::Index i = 0; i + p < x.rows(); ++i) out.push_back(DifferenceNorm(x, i, p));
}

EmpiricalScores ComputeEmpiricalScores(const Window& w, const ReferenceScales& s) {
  EmpiricalScores out;
  for (int p = 1; p <= 3; ++p) {
    out.rz[static_cast<std::size_t>(p - 1)] =
        MaxDifferenceNorm(w.z, p) / s.cz[static_cast<std::size_t>(p - 1)];
  }
  for (int p = 1; p <= 2; ++p) {
    out.ra[static_cast<std::size_t>(p - 1)] =
        MaxDifferenceNorm(w.a, p) / s.ca[static_cast<std::size_t>(p - 1)];
  }
  out.r_state = std::max({out.rz[0], out.rz[1], out.rz[2]});
  out.r_cmd = std::max(out.ra[0], out.ra[1]);
  out.r_pair = PairScore(w.z, s);
  return out;
}

}  // namespace pcid::eval
