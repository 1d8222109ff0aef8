#include "predictors/levenberg_marquardt.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace pcid::predictors {
namespace {

// Ceres' defaults (ceres::Solver::Options).
constexpr double kInitialRadius = 1e4;
constexpr double kMaxRadius = 1e16;
constexpr double kMinRadius = 1e-32;
constexpr double kMinDiagonal = 1e-6;
constexpr double kMaxDiagonal = 1e32;
constexpr double kMinRelativeDecrease = 1e-3;
constexpr int kMaxConsecutiveInvalidSteps = 5;

class LevenbergMarquardt {
 public:
  LevenbergMarquardt(const FitOptions& options, const IterationFn& on_iteration,
                     NormalEquationsProblem& problem, double* theta, FitSummary& summary)
      : o_(options),
        on_iteration_(on_iteration),
        problem_(problem),
        p_(problem.num_parameters()),
        x_(theta, p_),
        summary_(summary),
        gradient_(p_),
        jtj_(p_, p_),
        scale_(p_),
        h_(p_, p_),
        g_(p_),
        diagonal_(p_),
        a_(p_, p_),
        y_(p_),
        hy_(p_),
        delta_(p_),
        candidate_(p_),
        llt_(p_) {}

  void Run() {
    if (!Linearize(/*first=*/true)) {
      End("FAILURE", "Residual and Jacobian evaluation failed.");
      return;
    }
    summary_.initial_cost = cost_;
    reported_cost_ = cost_;
    while (CanContinue()) {
      ++iteration_;
      if (!TryStep()) return;
    }
  }

 private:
  // A new Jacobian at x: F, J^T r, and the scaled H and g (the scaling from the first one).
  bool Linearize(bool first) {
    if (!problem_.Linearize(x_.data(), &cost_, gradient_, jtj_)) return false;
    if (first) scale_ = (1.0 + jtj_.diagonal().array().sqrt()).inverse();
    h_.triangularView<Eigen::Lower>() = scale_.asDiagonal() * jtj_ * scale_.asDiagonal();
    g_ = scale_.cwiseProduct(gradient_);
    fresh_diagonal_ = true;
    return true;
  }

  // After each iteration, as Ceres' FinalizeIterationAndCheckIfMinimizerCanContinue: the
  // callback, then the iteration cap, the gradient and the radius.
  bool CanContinue() {
    if (on_iteration_ && !on_iteration_(iteration_, reported_cost_)) {
      return End("USER_FAILURE", "User callback returned SOLVER_ABORT.");
    }
    if (iteration_ >= o_.max_iterations) {
      return End("NO_CONVERGENCE", "Maximum number of iterations reached.");
    }
    if (gradient_.lpNorm<Eigen::Infinity>() <= o_.gradient_tolerance) {
      return End("CONVERGENCE", "Gradient tolerance reached.");
    }
    if (radius_ < kMinRadius) return End("CONVERGENCE", "Minimum trust region radius reached.");
    return true;
  }

  // One step try; false when the fit has ended. The cost reported for it is Ceres': the current
  // one after an accepted or an invalid step, the candidate's after a rejected one.
  bool TryStep() {
    const double model_decrease = ComputeStep();
    if (!(model_decrease > 0.0) || !std::isfinite(model_decrease)) {
      if (++invalid_steps_ >= kMaxConsecutiveInvalidSteps) {
        return End("FAILURE", "Number of consecutive invalid steps more than " +
                                  std::to_string(kMaxConsecutiveInvalidSteps));
      }
      Reject();
      reported_cost_ = cost_;
      return true;
    }
    invalid_steps_ = 0;
    candidate_ = x_ + delta_;
    double candidate_cost = 0.0;
    if (!problem_.Cost(candidate_.data(), &candidate_cost)) {
      candidate_cost = std::numeric_limits<double>::max();
    }
    // Ceres ends on these two before it records the step try: it is not counted.
    const double tolerance = o_.parameter_tolerance * (x_.norm() + o_.parameter_tolerance);
    if (delta_.norm() <= tolerance) {
      --iteration_;
      return End("CONVERGENCE", "Parameter tolerance reached.");
    }
    if (std::abs(cost_ - candidate_cost) <= o_.function_tolerance * cost_) {
      --iteration_;
      return End("CONVERGENCE", "Function tolerance reached.");
    }
    const double rho = (cost_ - candidate_cost) / model_decrease;
    if (!(rho > kMinRelativeDecrease)) {
      Reject();
      reported_cost_ = candidate_cost;
      return true;
    }
    Accept(rho, candidate_cost);
    reported_cost_ = cost_;
    if (!Linearize(/*first=*/false)) {
      return End("FAILURE", "Residual and Jacobian evaluation failed.");
    }
    return true;
  }

  // Solves (H + D / mu) y = -g and returns the model's decrease (NaN when Cholesky fails).
  double ComputeStep() {
    if (fresh_diagonal_) {
      diagonal_ = h_.diagonal().cwiseMax(kMinDiagonal).cwiseMin(kMaxDiagonal);
      fresh_diagonal_ = false;
    }
    a_.triangularView<Eigen::Lower>() = h_;
    a_.diagonal() += diagonal_ / radius_;
    llt_.compute(a_);
    if (llt_.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
    y_ = -g_;
    llt_.solveInPlace(y_);
    delta_ = scale_.cwiseProduct(y_);
    hy_.noalias() = h_.selfadjointView<Eigen::Lower>() * y_;
    return -(g_.dot(y_) + 0.5 * y_.dot(hy_));
  }

  void Accept(double rho, double candidate_cost) {
    x_ = candidate_;
    cost_ = candidate_cost;
    const double shrink = std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
    radius_ = std::min(kMaxRadius, radius_ / shrink);
    decrease_factor_ = 2.0;
  }

  void Reject() {
    radius_ /= decrease_factor_;
    decrease_factor_ *= 2.0;
  }

  bool End(const char* termination, const std::string& message) {
    summary_.iterations = iteration_;
    summary_.final_cost = cost_;
    summary_.termination = termination;
    summary_.message = message;
    return false;
  }

  const FitOptions& o_;
  const IterationFn& on_iteration_;
  NormalEquationsProblem& problem_;
  const int p_;
  Eigen::Map<Eigen::VectorXd> x_;
  FitSummary& summary_;
  Eigen::VectorXd gradient_;                    // J^T r at x
  Eigen::MatrixXd jtj_;                         // J^T J at x (lower triangle)
  Eigen::VectorXd scale_;                       // Jacobi scaling s
  Eigen::MatrixXd h_;                           // S J^T J S (lower triangle)
  Eigen::VectorXd g_;                           // S J^T r
  Eigen::VectorXd diagonal_;                    // D
  Eigen::MatrixXd a_;                           // H + D / mu
  Eigen::VectorXd y_, hy_, delta_, candidate_;  // y, H y, delta = S y, x + delta
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt_;
  double cost_ = 0.0;           // F(x)
  double reported_cost_ = 0.0;  // what the callback is told
  double radius_ = kInitialRadius;
  double decrease_factor_ = 2.0;
  bool fresh_diagonal_ = true;
  int iteration_ = 0;
  int invalid_steps_ = 0;
};

}  // namespace

void SolveLevenbergMarquardt(const FitOptions& options, const IterationFn& on_iteration,
                             NormalEquationsProblem& problem, double* theta, FitSummary& summary) {
  LevenbergMarquardt(options, on_iteration, problem, theta, summary).Run();
}

}  // namespace pcid::predictors
