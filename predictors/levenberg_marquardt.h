// A Levenberg-Marquardt minimizer on the normal equations, for the trust-region network fits
// (the ensemble members of eq. 8, the history predictor of eq. 21).
//
// Why not ceres::Solve: Ceres 2.1's DENSE_NORMAL_CHOLESKY stores the whole Jacobian (samples x
// outputs x parameters doubles, 50 MB for the history fit) and forms J^T J from it with Debian's
// baseline (SSE2) build of Eigen at every step try, accepted or not, plus some eight further
// passes over J (copy, finite check, column norms, scaling, J^T r, J x); Ceres takes no linear
// solver from outside. Here the problem forms J^T J and J^T r block by block while it evaluates
// the Jacobian (a block of it stays in the core's cache), in the widest vector kernel the
// processor runs (kernels.h, with the same bits on every one), and a rejected step re-solves the
// same normal equations with a larger damping instead of forming them again.
//
// The method is Ceres' TRUST_REGION minimizer with its LEVENBERG_MARQUARDT strategy and
// Ceres' default settings (docs: "Solving Non-linear Least Squares"), step for step:
//
//   Jacobi scaling   s_i = 1 / (1 + sqrt((J^T J)_ii)), from the first Jacobian; H = S J^T J S,
//                    g = S J^T r
//   step             (H + D / mu) y = -g, D = diag(H) clamped to [1e-6, 1e32] (taken afresh after
//                    each accepted step), delta = S y; mu the trust-region radius, first 1e4
//   model decrease   m = -(g^T y + y^T H y / 2); a step with m <= 0, or whose Cholesky fails,
//                    is invalid (more than 5 in a row: FAILURE)
//   step quality     rho = (F(x) - F(x + delta)) / m; accepted when rho > 1e-3:
//                    mu <- min(1e16, mu / max(1/3, 1 - (2 rho - 1)^3)); rejected (or invalid):
//                    mu <- mu / nu, nu <- 2 nu (nu = 2 after an acceptance)
//
// and it ends as Ceres does, termination CONVERGENCE when |F(x) - F(x + delta)| <=
// function_tolerance F(x) or ||delta|| <= parameter_tolerance (||x|| + parameter_tolerance) at a
// step try, or max_i |(J^T r)_i| <= gradient_tolerance at a new Jacobian, or mu < 1e-32;
// NO_CONVERGENCE after max_iterations step tries; USER_FAILURE when the callback stops it.
// F = 1/2 ||r||^2 throughout, Ceres' cost.
#pragma once

#include <Eigen/Core>

#include "predictors/fit.h"

namespace pcid::predictors {

// A least-squares problem F(x) = 1/2 ||r(x)||^2 seen through its normal equations.
class NormalEquationsProblem {
 public:
  virtual ~NormalEquationsProblem() = default;
  virtual int num_parameters() const = 0;
  // F(x); false when a residual is not finite.
  virtual bool Cost(const double* x, double* cost) = 0;
  // F(x), g = J^T r and the lower triangle of J^T J (its strict upper triangle may hold
  // anything); false when a residual or a derivative is not finite.
  virtual bool Linearize(const double* x, double* cost, Eigen::VectorXd& gradient,
                         Eigen::MatrixXd& jtj) = 0;
};

// Minimizes `problem` from theta (in place) with the tolerances and max_iterations of `options`
// (its other fields are the problem's business) and fills the summary's iterations, costs,
// termination and message. `on_iteration` (may be empty) is called after every step try with
// the iteration and the current cost, as Ceres' callbacks are; returning false stops the fit.
void SolveLevenbergMarquardt(const FitOptions& options, const IterationFn& on_iteration,
                             NormalEquationsProblem& problem, double* theta, FitSummary& summary);

}  // namespace pcid::predictors
