#include "eval/standardize.h"

#include <stdexcept>

namespace pcid::eval {

Standardizer Standardizer::Fit(std::span<const Episode* const> train, double epsilon) {
  Standardizer s;
  s.epsilon = epsilon;
  std::int64_t n = 0;
  Eigen::RowVector2d z_sum = Eigen::RowVector2d::Zero(), a_sum = Eigen::RowVector2d::Zero();
  for (const Episode* e : train) {
    z_sum += e->z.colwise().sum();
    a_sum += e->a.colwise().sum();
    n += e->frames();
  }
  if (n == 0) throw std::invalid_argument("Standardizer::Fit: no training frames");
  s.z_mean = z_sum / static_cast<double>(n);
  s.a_mean = a_sum / static_cast<double>(n);
  // Second pass for the centred sums of squares (numerically safer than E[x^2] - E[x]^2).
  Eigen::RowVector2d z_ss = Eigen::RowVector2d::Zero(), a_ss = Eigen::RowVector2d::Zero();
  for (const Episode* e : train) {
    z_ss += (e->z.rowwise() - s.z_mean).array().square().colwise().sum().matrix();
    a_ss += (e->a.rowwise() - s.a_mean).array().square().colwise().sum().matrix();
  }
  s.z_std = (z_ss / static_cast<double>(n)).cwiseSqrt();
  s.a_std = (a_ss / static_cast<double>(n)).cwiseSqrt();
  return s;
}

Trajectory Standardizer::StandardizeStates(const Trajectory& z) const {
  return ((z.rowwise() - z_mean).array().rowwise() / (z_std.array() + epsilon)).matrix();
}

Trajectory Standardizer::StandardizeCommands(const Trajectory& a) const {
  return ((a.rowwise() - a_mean).array().rowwise() / (a_std.array() + epsilon)).matrix();
}

Episode Standardizer::Apply(const Episode& e) const {
  Episode out;
  out.id = e.id;
  out.z = StandardizeStates(e.z);
  out.a = StandardizeCommands(e.a);
  return out;
}

}  // namespace pcid::eval
