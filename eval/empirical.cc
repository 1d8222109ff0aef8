#include "eval/empirical.h"

#include <algorithm>

#include "stats/metrics.h"

namespace pcid::eval {
namespace {

// Binomial weights of the forward difference (eq. 3): Delta^p x_i = sum_l (-1)^(p-l) C(p,l)
// x_{i+l}.
constexpr double kWeights[4][4] = {{1, 0, 0, 0}, {-1, 1, 0, 0}, {1, -2, 1, 0}, {-1, 3, -3, 1}};

template <typename M>
double MaxDifferenceNorm(const M& x, int p) {
  double best = 0.0;
  for (Eigen::Index i = 0; i + p < x.rows(); ++i) {
    Eigen::RowVector2d d = Eigen::RowVector2d::Zero();
    for (int l = 0; l <= p; ++l) d += kWeights[p][l] * x.row(i + l);
    best = std::max(best, d.norm());
  }
  return best;
}

}  // namespace

void AppendDifferenceNorms(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 2>>& x,
                           int p, std::vector<double>& out) {
  for (Eigen::Index i = 0; i + p < x.rows(); ++i) {
    Eigen::RowVector2d d = Eigen::RowVector2d::Zero();
    for (int l = 0; l <= p; ++l) d += kWeights[p][l] * x.row(i + l);
    out.push_back(d.norm());
  }
}

ReferenceScales FitReferenceScales(std::span<const Episode* const> train,
                                   const ReferenceScaleOptions& o) {
  ReferenceScales s;
  std::vector<double> v;
  for (int p = 1; p <= 3; ++p) {
    v.clear();
    for (const Episode* e : train) AppendDifferenceNorms(e->z, p, v);
    s.cz[static_cast<std::size_t>(p - 1)] =
        o.margin * stats::QuantileLinear(v, o.quantile) + o.epsilon;
  }
  for (int p = 1; p <= 2; ++p) {
    v.clear();
    for (const Episode* e : train) AppendDifferenceNorms(e->a, p, v);
    s.ca[static_cast<std::size_t>(p - 1)] =
        o.margin * stats::QuantileLinear(v, o.quantile) + o.epsilon;
  }
  s.eta = o.pair_eta * s.cz[0];
  return s;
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
  for (int i = 0; i < kHorizon + 1; ++i) {
    for (int j = i + 1; j < kHorizon + 1; ++j) {
      const double d = (w.z.row(j) - w.z.row(i)).norm();
      pair = std::max(pair, d / ((j - i) * s.cz[0] + s.eta));
    }
  }
  out.r_pair = pair;
  return out;
}

}  // namespace pcid::eval
