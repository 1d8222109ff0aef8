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

// Rows are taken in chunks of at most kChunk, the squares of a chunk held on the stack, so that
// the coordinates' terms are formed a column segment at a time (vectorized) and nothing is
// allocated.
constexpr Eigen::Index kChunk = 64;
using ChunkArray = Eigen::Array<double, Eigen::Dynamic, 1, 0, kChunk, 1>;

// The largest squared norm over rows i0 .. i0 + len - 1 of a difference whose coordinate c is
// term(c, i0, len) (an array expression over the rows), the squares summed coordinate by
// coordinate from the first: per row, the operations and order of Eigen's norm() of the row
// expression before its square root.
template <typename Term>
double MaxSquaredNorm(Eigen::Index coordinates, Eigen::Index rows, const Term& term) {
  double best = 0.0;
  for (Eigen::Index i0 = 0; i0 < rows; i0 += kChunk) {
    const Eigen::Index len = std::min(kChunk, rows - i0);
    ChunkArray sum = term(0, i0, len).square();
    for (Eigen::Index c = 1; c < coordinates; ++c) sum += term(c, i0, len).square();
    best = std::max(best, sum.maxCoeff());
  }
  return best;
}

// max_i ||Delta^p x_i||_2, each coordinate's difference formed term by term in l as
// DifferenceNorm forms it. The square root is taken once, of the largest square: a correctly
// rounded square root is monotone, so sqrt(max_i s_i) = max_i sqrt(s_i) bit for bit.
template <typename M>
double MaxDifferenceNorm(const M& x, int p) {
  const double* w = kWeights[p];
  const Eigen::Index rows = x.rows() - p;
  if (rows <= 0) return 0.0;
  auto seg = [&](Eigen::Index c, Eigen::Index i, Eigen::Index len) {
    return x.col(c).segment(i, len).array();
  };
  double best = 0.0;
  switch (p) {
    case 1:
      best = MaxSquaredNorm(x.cols(), rows, [&](Eigen::Index c, Eigen::Index i, Eigen::Index n) {
        return w[0] * seg(c, i, n) + w[1] * seg(c, i + 1, n);
      });
      break;
    case 2:
      best = MaxSquaredNorm(x.cols(), rows, [&](Eigen::Index c, Eigen::Index i, Eigen::Index n) {
        return w[0] * seg(c, i, n) + w[1] * seg(c, i + 1, n) + w[2] * seg(c, i + 2, n);
      });
      break;
    default:
      best = MaxSquaredNorm(x.cols(), rows, [&](Eigen::Index c, Eigen::Index i, Eigen::Index n) {
        return w[0] * seg(c, i, n) + w[1] * seg(c, i + 1, n) + w[2] * seg(c, i + 2, n) +
               w[3] * seg(c, i + 3, n);
      });
  }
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
    const double best =
        MaxSquaredNorm(z.cols(), n - gap, [&](Eigen::Index c, Eigen::Index i, Eigen::Index len) {
          return z.col(c).segment(i + gap, len).array() - z.col(c).segment(i, len).array();
        });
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
