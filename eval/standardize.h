// Per-coordinate standardization with train-split statistics (paper eq. 2):
//   z~_j = (z_j - mean_j) / (std_j + eps),   a~_k = (a_k - mean_k) / (std_k + eps),
// with the population standard deviation (divisor n) over every frame of the training episodes.
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "eval/dataset.h"

namespace pcid::eval {

struct Standardizer {
  Eigen::RowVector2d z_mean = Eigen::RowVector2d::Zero();
  Eigen::RowVector2d z_std = Eigen::RowVector2d::Ones();
  Eigen::RowVector2d a_mean = Eigen::RowVector2d::Zero();
  Eigen::RowVector2d a_std = Eigen::RowVector2d::Ones();
  double epsilon = 1e-6;

  // Fits means and population stds over every frame of the given (training) episodes.
  static Standardizer Fit(std::span<const Episode* const> train, double epsilon);

  Trajectory StandardizeStates(const Trajectory& z) const;
  Trajectory StandardizeCommands(const Trajectory& a) const;
  Episode Apply(const Episode& e) const;
};

}  // namespace pcid::eval
