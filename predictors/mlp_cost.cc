#include "predictors/mlp_cost.h"

#include <stdexcept>

namespace pcid::predictors {

MlpBatchCost::MlpBatchCost(const Mlp* mlp, Eigen::Ref<const Eigen::MatrixXd> x,
                           Eigen::Ref<const Eigen::MatrixXd> t, const Eigen::VectorXd* sqrt_weights)
    : mlp_(mlp), x_(x), t_(t), sqrt_weights_(sqrt_weights) {
  set_num_residuals(static_cast<int>(t.size()));
  mutable_parameter_block_sizes()->push_back(mlp->num_parameters());
}

bool MlpBatchCost::Evaluate(double const* const* parameters, double* residuals,
                            double** jacobians) const {
  const double* theta = parameters[0];
  y_.resize(t_.rows(), t_.cols());
  const double* scale = sqrt_weights_ ? sqrt_weights_->data() : nullptr;
  if (jacobians && jacobians[0]) {
    mlp_->ForwardJacobian(theta, x_, y_, scale, jacobians[0], ws_);
  } else {
    mlp_->Forward(theta, x_, y_, ws_);
  }
  Eigen::Map<Eigen::MatrixXd> r(residuals, t_.rows(), t_.cols());
  r = y_ - t_;
  if (sqrt_weights_) r = r.array().colwise() * sqrt_weights_->array();
  return r.allFinite();
}

L2Cost::L2Cost(int num_parameters, double l2) : sqrt_l2_(std::sqrt(l2)) {
  set_num_residuals(num_parameters);
  mutable_parameter_block_sizes()->push_back(num_parameters);
}

bool L2Cost::Evaluate(double const* const* parameters, double* residuals,
                      double** jacobians) const {
  const int n = num_residuals();
  Eigen::Map<Eigen::VectorXd>(residuals, n) =
      sqrt_l2_ * Eigen::Map<const Eigen::VectorXd>(parameters[0], n);
  if (jacobians && jacobians[0]) {
    Eigen::Map<Eigen::MatrixXd> J(jacobians[0], n, n);
    J.setZero();
    J.diagonal().setConstant(sqrt_l2_);
  }
  return true;
}

MlpLeastSquaresFunction::MlpLeastSquaresFunction(const Mlp* mlp, const Eigen::MatrixXd* x,
                                                 const Eigen::MatrixXd* t,
                                                 const Eigen::VectorXd* weights, double l2,
                                                 int batch_size)
    : mlp_(mlp), x_(x), t_(t), weights_(weights), l2_(l2), batch_size_(batch_size) {
  if (batch_size_ < 1) throw std::invalid_argument("MlpLeastSquaresFunction: batch_size < 1");
}

bool MlpLeastSquaresFunction::Evaluate(const double* parameters, double* cost,
                                       double* gradient) const {
  const int P = mlp_->num_parameters();
  Eigen::Map<const Eigen::VectorXd> theta(parameters, P);
  double c = 0.5 * l2_ * theta.squaredNorm();
  if (gradient) Eigen::Map<Eigen::VectorXd>(gradient, P) = l2_ * theta;
  const Eigen::Index n = x_->cols();
  for (Eigen::Index begin = 0; begin < n; begin += batch_size_) {
    const Eigen::Index m = std::min<Eigen::Index>(batch_size_, n - begin);
    const auto xb = x_->middleCols(begin, m);
    y_.resize(t_->rows(), m);
    mlp_->Forward(parameters, xb, y_, ws_);
    g_ = y_ - t_->middleCols(begin, m);  // residual, then w-weighted into dF/dy
    if (weights_) {
      c += 0.5 * (g_.array().square().colwise() * weights_->array()).sum();
      g_ = g_.array().colwise() * weights_->array();
    } else {
      c += 0.5 * g_.squaredNorm();
    }
    if (gradient) mlp_->Backward(parameters, xb, g_, gradient, ws_);
  }
  *cost = c;
  return std::isfinite(c);
}

MlpNormalEquations::MlpNormalEquations(const Mlp* mlp, const Eigen::MatrixXd* x,
                                       const Eigen::MatrixXd* t,
                                       const Eigen::VectorXd* sqrt_weights, double l2)
    : mlp_(mlp),
      x_(x),
      t_(t),
      sqrt_weights_(sqrt_weights),
      l2_(l2),
      gram_(internal::BestGramUpper()),
      jacobian_(static_cast<std::size_t>(kChunkSamples) * static_cast<std::size_t>(t->rows()) *
                static_cast<std::size_t>(mlp->num_parameters())) {}

double MlpNormalEquations::ChunkResiduals(Eigen::Index begin, Eigen::Index m) {
  r_ = y_ - t_->middleCols(begin, m);
  if (sqrt_weights_) r_ = r_.array().colwise() * sqrt_weights_->array();
  return 0.5 * r_.squaredNorm();
}

bool MlpNormalEquations::Cost(const double* theta, double* cost) {
  const int P = mlp_->num_parameters();
  double c = 0.5 * l2_ * Eigen::Map<const Eigen::VectorXd>(theta, P).squaredNorm();
  const Eigen::Index n = x_->cols();
  for (Eigen::Index begin = 0; begin < n; begin += kChunkSamples) {
    const Eigen::Index m = std::min<Eigen::Index>(kChunkSamples, n - begin);
    y_.resize(t_->rows(), m);
    mlp_->Forward(theta, x_->middleCols(begin, m), y_, ws_);
    c += ChunkResiduals(begin, m);
  }
  *cost = c;
  return std::isfinite(c);
}

bool MlpNormalEquations::Linearize(const double* theta, double* cost, Eigen::VectorXd& gradient,
                                   Eigen::MatrixXd& jtj) {
  const int P = mlp_->num_parameters();
  const Eigen::Map<const Eigen::VectorXd> th(theta, P);
  double c = 0.5 * l2_ * th.squaredNorm();
  gradient = l2_ * th;
  jtj.setZero(P, P);
  const double* scale = sqrt_weights_ ? sqrt_weights_->data() : nullptr;
  const Eigen::Index n = x_->cols();
  for (Eigen::Index begin = 0; begin < n; begin += kChunkSamples) {
    const Eigen::Index m = std::min<Eigen::Index>(kChunkSamples, n - begin);
    const auto rows = static_cast<int>(m * t_->rows());
    y_.resize(t_->rows(), m);
    mlp_->ForwardJacobian(theta, x_->middleCols(begin, m), y_, scale, jacobian_.data(), ws_);
    c += ChunkResiduals(begin, m);
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>
        J(jacobian_.data(), rows, P);
    gradient.noalias() += J.transpose() * Eigen::Map<const Eigen::VectorXd>(r_.data(), rows);
    gram_(jacobian_.data(), P, rows, P, jtj.data(), P);  // jtj's lower triangle, column-major
  }
  jtj.diagonal().array() += l2_;
  *cost = c;
  return std::isfinite(c) && gradient.allFinite() && jtj.diagonal().allFinite();
}

}  // namespace pcid::predictors
