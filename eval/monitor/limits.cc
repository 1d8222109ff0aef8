#include "eval/monitor/limits.h"

#include <algorithm>
#include <cmath>

namespace pcid::eval {
namespace {

bool Fail(std::string* error, const std::string& what) {
  if (error) *error = what;
  return false;
}

bool BoundsValid(const std::vector<double>& lo, const std::vector<double>& hi, int dim,
                 const std::string& name, std::string* error) {
  const std::string field = "limits." + name;
  if (lo.size() != hi.size()) {
    return Fail(error, field + "_lower and " + field + "_upper must have the same length");
  }
  if (!lo.empty() && lo.size() != 1 && lo.size() != static_cast<std::size_t>(dim)) {
    return Fail(error, field +
                           "_lower: give no bound, one for every coordinate, or one per "
                           "coordinate (" +
                           std::to_string(dim) + ")");
  }
  for (std::size_t j = 0; j < lo.size(); ++j) {
    if (!std::isfinite(lo[j]) || !std::isfinite(hi[j]) || !(lo[j] < hi[j])) {
      return Fail(error, field + "_lower/_upper: bounds must be finite with lower < upper");
    }
  }
  return true;
}

// max over rows and coordinates of max(0, lo - x, x - hi) / (hi - lo).
double BoundViolation(const std::vector<double>& lo, const std::vector<double>& hi,
                      const Eigen::Ref<const Eigen::MatrixXd>& x) {
  if (lo.empty()) return 0.0;
  double worst = 0.0;
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    const std::size_t b = lo.size() == 1 ? 0 : static_cast<std::size_t>(j);
    const double width = hi[b] - lo[b];
    const double below = lo[b] - x.col(j).minCoeff(), above = x.col(j).maxCoeff() - hi[b];
    worst = std::max(worst, std::max(below, above) / width);
  }
  return worst;
}

}  // namespace

bool ConstraintLimits::IsValid(int state_dim, int command_dim, std::string* error) const {
  if (!BoundsValid(state_lower, state_upper, state_dim, "state", error) ||
      !BoundsValid(command_lower, command_upper, command_dim, "command", error)) {
    return false;
  }
  if (!(max_step >= 0) || !std::isfinite(max_step)) {
    return Fail(error, "limits.max_step must be finite and >= 0 (0: no displacement limit)");
  }
  return true;
}

double LimitScore(const ConstraintLimits& limits, const Eigen::Ref<const Eigen::MatrixXd>& z,
                  const Eigen::Ref<const Eigen::MatrixXd>& a) {
  double worst = std::max(BoundViolation(limits.state_lower, limits.state_upper, z),
                          BoundViolation(limits.command_lower, limits.command_upper, a));
  if (limits.max_step > 0) {
    for (Eigen::Index i = 0; i + 1 < z.rows(); ++i) {
      const double step = (z.row(i + 1) - z.row(i)).norm();
      worst = std::max(worst, (step - limits.max_step) / limits.max_step);
    }
  }
  return worst;
}

}  // namespace pcid::eval
