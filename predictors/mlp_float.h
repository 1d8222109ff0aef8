// The least-squares objective of MlpLeastSquaresFunction evaluated in single precision, for the
// line-search fits of large networks (the paper's 4 x 256 and 5 x 384 MLPs), where the gradient's
// matrix products are nearly all of a fit's time and float products (pcid's kernel, kernels.h)
// run at about twice the rate of double ones.
//
//   F(theta) = 1/2 sum_b sum_o w_o (f(x_b; theta)_o - t_{b,o})^2 + (l2 / 2) ||theta||^2
//
// Each batch of samples is evaluated in float (theta rounded to float, activations and their
// slopes in float); its cost and gradient are then added in double, in batch order, so the
// result does not depend on how batches were spread over threads. The l2 term is exact (double).
// What it is not: the double-precision objective. Its values differ from MlpLeastSquaresFunction's
// by float rounding (relative ~1e-6), which is far below the tolerances a line search stops at.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <vector>

#include "predictors/mlp.h"

namespace pcid::predictors {

class FloatLeastSquares : public ceres::FirstOrderFunction {
 public:
  // x: inputs x n, t: outputs x n, weights: outputs (or nullptr for 1). The data are copied in
  // float once. num_threads >= 1 threads share the batches of one evaluation.
  FloatLeastSquares(const Mlp* mlp, const Eigen::MatrixXd& x, const Eigen::MatrixXd& t,
                    const Eigen::VectorXd* weights, double l2, int batch_size, int num_threads);
  // F(theta) into *cost, and its gradient into `gradient` (num_parameters doubles) when not
  // null. False when F is not finite.
  bool Evaluate(const double* theta, double* cost, double* gradient) const override;
  int NumParameters() const override { return mlp_->num_parameters(); }

 private:
  struct Workspace {
    std::vector<Eigen::MatrixXf> post, slope;  // h_l and act'(a_l), as Mlp::Workspace
    Eigen::MatrixXf delta, delta_prev, y;
    Eigen::MatrixXf transposed;  // a layer's W^T, packed for the backward product
  };
  // One batch: its cost into *cost and its gradient (without l2) into grad.
  void Batch(Eigen::Index begin, Eigen::Index m, Workspace& ws, double* cost,
             Eigen::VectorXf& grad) const;
  void Forward(Eigen::Index begin, Eigen::Index m, Workspace& ws) const;
  void Backward(Workspace& ws, Eigen::VectorXf& grad) const;
  void Activate(const Eigen::MatrixXf& pre, Eigen::MatrixXf& post, Eigen::MatrixXf& slope) const;

  const Mlp* mlp_;
  Eigen::MatrixXf x_, t_;
  Eigen::VectorXf weights_;  // empty for unit weights
  double l2_;
  int batch_size_, num_threads_;
  // Scratch of one evaluation (Ceres calls Evaluate from one thread at a time).
  mutable Eigen::VectorXf theta_;                    // theta rounded to float
  mutable std::vector<double> batch_cost_;           // per batch
  mutable std::vector<Eigen::VectorXf> batch_grad_;  // per batch
  mutable std::vector<Workspace> workspaces_;        // per thread
};

}  // namespace pcid::predictors
