#include "eval/monitor/empirical.h"

#include <algorithm>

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

template <typename M>
double MaxDifferenceNorm(const M& x, int p) {
  double best = 0.0;
  for (Eigen::Index i = 0; i + p < x.rows(); ++i) best = std::max(best, DifferenceNorm(x, i, p));
  return best;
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
  double pair = 0.0;
  const Eigen::Index n = w.z.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      const double d = (w.z.row(j) - w.z.row(i)).norm();
      pair = std::max(pair, d / (static_cast<double>(j - i) * s.cz[0] + s.eta));
    }
  }
  out.r_pair = pair;
  return out;
}

}  // namespace pcid::eval
