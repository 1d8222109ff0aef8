// Ceres cost functions for fitting an Mlp by least squares.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>

#include "predictors/kernels.h"
#include "predictors/levenberg_marquardt.h"
#include "predictors/mlp.h"

namespace pcid::predictors {

// One residual block per batch of training samples:
//
//   r_{b,o}(theta) = sqrt(w_o) (f(x_b; theta)_o - t_{b,o}),   b in the batch, o = 1..outputs,
//
// with the network's analytic Jacobian (no per-scalar autodiff). With unit weights this is the
// one-step delta regression of the ensemble members and the history predictor (paper eqs. 8 and
// A.2: f_m(z~_i, a~_i) -> Delta z~); with w_o rising linearly from 1.0 to 1.5 over the horizon it
// is the direct predictor's horizon-weighted loss (section 4, "Predictors"). One parameter block:
// the whole flat theta. Each instance owns its workspace; Ceres never evaluates one residual
// block from two threads at once.
class MlpBatchCost : public ceres::CostFunction {
 public:
  // x: inputs x n, t: outputs x n, sqrt_weights: outputs (or empty for 1). Views must outlive
  // the cost function.
  MlpBatchCost(const Mlp* mlp, Eigen::Ref<const Eigen::MatrixXd> x,
               Eigen::Ref<const Eigen::MatrixXd> t, const Eigen::VectorXd* sqrt_weights);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const Mlp* mlp_;
  Eigen::Ref<const Eigen::MatrixXd> x_, t_;
  const Eigen::VectorXd* sqrt_weights_;
  mutable Mlp::Workspace ws_;
  mutable Eigen::MatrixXd y_;
};

// Weight decay as residuals r = sqrt(l2) theta, i.e. cost (l2 / 2) ||theta||^2.
class L2Cost : public ceres::CostFunction {
 public:
  L2Cost(int num_parameters, double l2);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  double sqrt_l2_;
};

// The same least-squares objective as a first-order function for Ceres' line-search solver,
//
//   F(theta) = 1/2 sum_b sum_o w_o (f(x_b; theta)_o - t_{b,o})^2 + (l2 / 2) ||theta||^2,
//
// with the gradient by backpropagation, O(parameters x samples): used where the Jacobian of a
// large network over every sample would not fit in memory (the direct predictor). Batches are
// evaluated in order, so the sum is deterministic.
class MlpLeastSquaresFunction : public ceres::FirstOrderFunction {
 public:
  MlpLeastSquaresFunction(const Mlp* mlp, const Eigen::MatrixXd* x, const Eigen::MatrixXd* t,
                          const Eigen::VectorXd* weights, double l2, int batch_size);
  bool Evaluate(const double* parameters, double* cost, double* gradient) const override;
  int NumParameters() const override { return mlp_->num_parameters(); }

 private:
  const Mlp* mlp_;
  const Eigen::MatrixXd* x_;
  const Eigen::MatrixXd* t_;
  const Eigen::VectorXd* weights_;
  double l2_;
  int batch_size_;
  mutable Mlp::Workspace ws_;
  mutable Eigen::MatrixXd y_, g_;
};

// MlpBatchCost's problem, with the weight decay (l2 / 2) ||theta||^2, seen through its normal
// equations (levenberg_marquardt.h):
//
//   F = 1/2 sum_b sum_o w_o (f(x_b; theta)_o - t_{b,o})^2 + (l2 / 2) ||theta||^2,
//   g = J^T r,  J^T J = sum over blocks of J_B^T J_B + l2 I,
//
// the analytic Jacobian evaluated kChunkSamples samples at a time (a block of 128 x 374 doubles
// for the history predictor, in the core's cache) and multiplied out at once by the Gram kernel
// (kernels.h), in sample order, so the sums do not depend on the processor. J is never stored.
class MlpNormalEquations : public NormalEquationsProblem {
 public:
  static constexpr int kChunkSamples = 64;

  // x: inputs x n, t: outputs x n, sqrt_weights: outputs (or null for 1). They must outlive it.
  MlpNormalEquations(const Mlp* mlp, const Eigen::MatrixXd* x, const Eigen::MatrixXd* t,
                     const Eigen::VectorXd* sqrt_weights, double l2);
  int num_parameters() const override { return mlp_->num_parameters(); }
  bool Cost(const double* theta, double* cost) override;
  bool Linearize(const double* theta, double* cost, Eigen::VectorXd& gradient,
                 Eigen::MatrixXd& jtj) override;

 private:
  // The chunk's weighted residuals into r_ (outputs x m); returns 1/2 their squared norm.
  double ChunkResiduals(Eigen::Index begin, Eigen::Index m);

  const Mlp* mlp_;
  const Eigen::MatrixXd* x_;
  const Eigen::MatrixXd* t_;
  const Eigen::VectorXd* sqrt_weights_;
  double l2_;
  internal::GramKernel gram_;
  Mlp::Workspace ws_;
  Eigen::MatrixXd y_, r_;
  std::vector<double> jacobian_;  // one chunk, row-major (m outputs) x parameters
};

}  // namespace pcid::predictors
