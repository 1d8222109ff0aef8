// Fitting an Mlp to (x, t) pairs as a nonlinear least-squares problem in Ceres.
#pragma once

#include <ceres/types.h>

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "predictors/mlp.h"

namespace pcid::predictors {

struct FitOptions {
  // ceres::TRUST_REGION: Ceres' trust-region solver (trust_region_strategy_type, by default
  //   Levenberg-Marquardt) on residual blocks of batch_size samples with the analytic Jacobian
  //   (memory: samples x outputs x parameters doubles).
  // ceres::LINE_SEARCH: Ceres' gradient-problem solver (line_search_direction_type, by default
  //   L-BFGS) on the same objective with a backpropagated gradient (memory: the data and the
  //   parameters), for networks whose Jacobian would not fit.
  ceres::MinimizerType minimizer_type = ceres::TRUST_REGION;
  ceres::TrustRegionStrategyType trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  ceres::LineSearchDirectionType line_search_direction_type = ceres::LBFGS;
  // Trust region only: DENSE_NORMAL_CHOLESKY, DENSE_QR or CGNR (iterative, conjugate gradients).
  ceres::LinearSolverType linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  // Trust region only, for LEVENBERG_MARQUARDT with DENSE_NORMAL_CHOLESKY: "pcid" solves with
  // pcid's normal-equations Levenberg-Marquardt (levenberg_marquardt.h: Ceres' method and
  // defaults, J^T J formed block by block in vector kernels, J never stored; batch_size is then
  // not used), "ceres" with ceres::Solve. Other strategies and solvers always use Ceres.
  std::string trust_region_solver = "pcid";
  // A cap: a fit should end by the tolerances below (termination CONVERGENCE), and the stored
  // termination says which happened.
  int max_iterations = 500;
  int batch_size = 256;  // samples per residual block (LM) or per gradient batch (L-BFGS)
  int num_threads = 1;   // Ceres threads inside one fit; 1 keeps the fit bit-reproducible
  // Ceres' own defaults: the fit ends when an iteration changes the cost by less than
  // function_tolerance times the cost, the max-norm of the gradient falls below
  // gradient_tolerance, or a step changes theta by less than parameter_tolerance relative.
  double function_tolerance = 1e-6;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;
  // Weight decay: adds (l2 / 2) ||theta||^2 to the cost (1/2 the sum of squared residuals, not
  // their mean). Without it the hidden units' weights have flat directions, the minimum is not
  // isolated and a fit drifts instead of converging.
  double l2 = 0.0;
  // Start from the least-squares linear map: S and b_L solve the (ridge-regularized) linear
  // regression of t on x, so the hidden units start by fitting what the linear path leaves.
  bool linear_init = true;
  double ridge = 1e-9;              // ridge on the linear initialization (relative to trace)
  double output_init_scale = 0.01;  // scale of the initial output-layer weights
  int lbfgs_rank = 20;
  // Line search only: evaluate the objective and its gradient in single precision
  // (FloatLeastSquares, predictors/mlp_float.h) with the batches shared by num_threads threads,
  // summed in double in batch order so that the fit does not depend on the thread count. About
  // twice as fast for large networks; the objective then differs from the double one by float
  // rounding. For the paper's networks (configs/pusht_paper_arch.toml).
  bool single_precision = false;
  // Start from the theta passed in (it must have num_parameters() entries) instead of a random
  // initialization; linear_init is then ignored.
  bool warm_start = false;

  // True when Ceres would accept the options (Ceres' own Solver::Options::IsValid or
  // GradientProblemSolver::Options::IsValid) and pcid's ranges hold: batch_size >= 1,
  // max_iterations >= 0, tolerances, l2, ridge >= 0, lbfgs_rank >= 1, num_threads >= 1, a dense or
  // CGNR linear solver, trust_region_solver "pcid" or "ceres". Otherwise false with the reason
  // (naming the option) in *error.
  bool IsValid(std::string* error) const;
  bool operator==(const FitOptions&) const = default;
};

// True when a fit with these options runs pcid's Levenberg-Marquardt (levenberg_marquardt.h).
bool UsesPcidLevenbergMarquardt(const FitOptions& options);

// The name a fit's minimizer is stored under: "levenberg_marquardt" or "dogleg" for the trust
// region, the lower-case line-search direction ("lbfgs", "bfgs", ...) for line search.
std::string MinimizerLabel(const FitOptions& options);

struct FitSummary {
  std::string minimizer;
  int iterations = 0;
  double initial_cost = 0.0;  // 1/2 sum of squared (weighted) residuals at the start
  double final_cost = 0.0;
  std::string termination;  // Ceres' termination type: CONVERGENCE, NO_CONVERGENCE, ...
  std::string message;
  double seconds = 0.0;
  std::int64_t num_residuals = 0;
  int num_parameters = 0;
};

// Called after every iteration with (iteration, cost); returning false stops the fit at once
// (termination USER_FAILURE), e.g. when the user interrupts a run.
using IterationFn = std::function<bool(int, double)>;

// Fits theta for x (inputs x n) -> t (outputs x n) with per-output weights (size outputs, or
// empty for 1). `seed` draws the initial hidden weights. theta is resized and overwritten (or,
// with warm_start, read as the starting point). Throws std::invalid_argument for options that
// are not IsValid or data that do not match the architecture.
FitSummary FitMlp(const Mlp& mlp, const Eigen::MatrixXd& x, const Eigen::MatrixXd& t,
                  const Eigen::VectorXd& weights, const FitOptions& options, std::uint64_t seed,
                  std::vector<double>& theta, const IterationFn& on_iteration = {});

// Least-squares [S b] for t ~ S x + b with per-output weights irrelevant (each output's
// regression is separate): returns S (outputs x inputs) and b.
void LinearLeastSquares(const Eigen::MatrixXd& x, const Eigen::MatrixXd& t, double ridge,
                        Eigen::MatrixXd& S, Eigen::VectorXd& b);

}  // namespace pcid::predictors
