#include "eval/monitor/standardize.h"

namespace pcid::eval {

Eigen::MatrixXd Standardizer::StandardizeStates(const Eigen::MatrixXd& z) const {
  Eigen::MatrixXd out(z.rows(), z.cols());
  StandardizeStates(z, out);
  return out;
}

Eigen::MatrixXd Standardizer::StandardizeCommands(const Eigen::MatrixXd& a) const {
  Eigen::MatrixXd out(a.rows(), a.cols());
  StandardizeCommands(a, out);
  return out;
}

Eigen::MatrixXd Standardizer::RestoreStates(const Eigen::MatrixXd& z) const {
  return ((z.array().rowwise() * (z_std.array() + epsilon)).rowwise() + z_mean.array()).matrix();
}

Eigen::MatrixXd Standardizer::RestoreCommands(const Eigen::MatrixXd& a) const {
  return ((a.array().rowwise() * (a_std.array() + epsilon)).rowwise() + a_mean.array()).matrix();
}

}  // namespace pcid::eval
