// The Ceres plumbing every network fit shares (FitMlp, FitHorizonCausalMlp): the solver options
// taken from FitOptions, the callback that lets a caller stop a fit, the batched least-squares
// problem every network fit solves (the ensemble members of eq. 8, the history and direct
// predictors), and Ceres' summary copied into ours. Internal to predictors/.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "predictors/fit.h"
#include "predictors/mlp.h"

namespace pcid::predictors {

// Stops the solver (SOLVER_ABORT, termination USER_FAILURE) when `fn` returns false.
class StopCallback : public ceres::IterationCallback {
 public:
  explicit StopCallback(const IterationFn& fn) : fn_(fn) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (fn_ && !fn_(s.iteration, s.cost)) return ceres::SOLVER_ABORT;
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const IterationFn& fn_;
};

// Ceres' options for the trust-region and the line-search solver, from ours; `callback` may be
// null (as for IsValid).
ceres::Solver::Options TrustRegionOptions(const FitOptions& options, StopCallback* callback);
ceres::GradientProblemSolver::Options LineSearchOptions(const FitOptions& options,
                                                        StopCallback* callback);

// A summary with what is known before solving: the minimizer, P and the residual count.
FitSummary StartSummary(const FitOptions& options, int num_parameters, std::int64_t residuals);

// Adds the residual blocks of 1/2 sum_i w (f(x_i) - t_i)^2, one block per batch of batch_size
// columns, and the L2 block when options.l2 > 0. `sqrt_w` (per output) may be empty. The
// problem keeps pointers to x, t and sqrt_w: they must outlive it.
void AddBatchResiduals(const Mlp& mlp, const Eigen::MatrixXd& x, const Eigen::MatrixXd& t,
                       const Eigen::VectorXd& sqrt_w, const FitOptions& options,
                       std::vector<double>& theta, ceres::Problem& problem);

// Solves and copies Ceres' summary into `summary`.
void SolveTrustRegion(const FitOptions& options, const IterationFn& on_iteration,
                      ceres::Problem& problem, FitSummary& summary);
void SolveLineSearch(const FitOptions& options, const IterationFn& on_iteration,
                     const ceres::GradientProblem& problem, double* theta, FitSummary& summary);

}  // namespace pcid::predictors
