#include "predictors/solve.h"

#include <algorithm>

#include "predictors/mlp_cost.h"

namespace pcid::predictors {
namespace {

// The settings both of Ceres' solvers take from our FitOptions.
template <typename CeresOptions>
void ApplyCommonOptions(const FitOptions& options, StopCallback* callback, CeresOptions& so) {
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.gradient_tolerance = options.gradient_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  if (callback) so.callbacks.push_back(callback);
}

// Copies what both of Ceres' summaries report into ours.
template <typename CeresSummary>
void CopySummary(const CeresSummary& s, FitSummary& out) {
  out.iterations = static_cast<int>(s.iterations.size()) - 1;
  out.initial_cost = s.initial_cost;
  out.final_cost = s.final_cost;
  out.termination = ceres::TerminationTypeToString(s.termination_type);
  out.message = s.message;
}

}  // namespace

ceres::Solver::Options TrustRegionOptions(const FitOptions& o, StopCallback* callback) {
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = o.trust_region_strategy_type;
  so.linear_solver_type = o.linear_solver_type;
  so.num_threads = o.num_threads;
  ApplyCommonOptions(o, callback, so);
  return so;
}

ceres::GradientProblemSolver::Options LineSearchOptions(const FitOptions& o,
                                                        StopCallback* callback) {
  ceres::GradientProblemSolver::Options so;
  so.line_search_direction_type = o.line_search_direction_type;
  so.max_lbfgs_rank = o.lbfgs_rank;
  ApplyCommonOptions(o, callback, so);
  return so;
}

FitSummary StartSummary(const FitOptions& options, int num_parameters, std::int64_t residuals) {
  FitSummary summary;
  summary.minimizer = MinimizerLabel(options);
  summary.num_parameters = num_parameters;
  summary.num_residuals = residuals;
  return summary;
}

void AddBatchResiduals(const Mlp& mlp, const Eigen::MatrixXd& x, const Eigen::MatrixXd& t,
                       const Eigen::VectorXd& sqrt_w, const FitOptions& options,
                       std::vector<double>& theta, ceres::Problem& problem) {
  const Eigen::Index n = x.cols();
  for (Eigen::Index begin = 0; begin < n; begin += options.batch_size) {
    const Eigen::Index m = std::min<Eigen::Index>(options.batch_size, n - begin);
    problem.AddResidualBlock(new MlpBatchCost(&mlp, x.middleCols(begin, m), t.middleCols(begin, m),
                                              sqrt_w.size() ? &sqrt_w : nullptr),
                             nullptr, theta.data());
  }
  if (options.l2 > 0) {
    problem.AddResidualBlock(new L2Cost(mlp.num_parameters(), options.l2), nullptr, theta.data());
  }
}

void SolveTrustRegion(const FitOptions& options, const IterationFn& on_iteration,
                      ceres::Problem& problem, FitSummary& summary) {
  StopCallback callback(on_iteration);
  const ceres::Solver::Options so = TrustRegionOptions(options, &callback);
  ceres::Solver::Summary s;
  ceres::Solve(so, &problem, &s);
  CopySummary(s, summary);
}

void SolveLineSearch(const FitOptions& options, const IterationFn& on_iteration,
                     const ceres::GradientProblem& problem, double* theta, FitSummary& summary) {
  StopCallback callback(on_iteration);
  const ceres::GradientProblemSolver::Options so = LineSearchOptions(options, &callback);
  ceres::GradientProblemSolver::Summary s;
  ceres::Solve(so, problem, theta, &s);
  CopySummary(s, summary);
}

}  // namespace pcid::predictors
