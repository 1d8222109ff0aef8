#include "predictors/fit.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <cctype>
#include <chrono>
#include <memory>
#include <stdexcept>

#include "predictors/levenberg_marquardt.h"
#include "predictors/mlp_cost.h"
#include "predictors/mlp_float.h"
#include "predictors/solve.h"
#include "stats/random.h"

namespace pcid::predictors {
namespace {

std::string Lower(const char* s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

}  // namespace

std::string MinimizerLabel(const FitOptions& o) {
  if (o.minimizer_type == ceres::TRUST_REGION) {
    return Lower(ceres::TrustRegionStrategyTypeToString(o.trust_region_strategy_type));
  }
  return Lower(ceres::LineSearchDirectionTypeToString(o.line_search_direction_type));
}

bool UsesPcidLevenbergMarquardt(const FitOptions& o) {
  return o.minimizer_type == ceres::TRUST_REGION &&
         o.trust_region_strategy_type == ceres::LEVENBERG_MARQUARDT &&
         o.linear_solver_type == ceres::DENSE_NORMAL_CHOLESKY && o.trust_region_solver == "pcid";
}

bool FitOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (batch_size < 1) return fail("batch_size must be >= 1");
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (!(l2 >= 0) || !(ridge >= 0)) return fail("l2 and ridge must be >= 0");
  if (lbfgs_rank < 1) return fail("lbfgs_rank must be >= 1");
  if (!(output_init_scale >= 0)) return fail("output_init_scale must be >= 0");
  if (trust_region_solver != "pcid" && trust_region_solver != "ceres") {
    return fail("trust_region_solver must be pcid or ceres, not " + trust_region_solver);
  }
  std::string ceres_error;
  if (minimizer_type == ceres::TRUST_REGION) {
    if (linear_solver_type != ceres::DENSE_NORMAL_CHOLESKY &&
        linear_solver_type != ceres::DENSE_QR && linear_solver_type != ceres::CGNR) {
      return fail("linear_solver must be dense_normal_cholesky, dense_qr or cgnr, not " +
                  Lower(ceres::LinearSolverTypeToString(linear_solver_type)));
    }
    if (!TrustRegionOptions(*this, nullptr).IsValid(&ceres_error)) return fail(ceres_error);
  } else if (!LineSearchOptions(*this, nullptr).IsValid(&ceres_error)) {
    return fail(ceres_error);
  }
  return true;
}

void LinearLeastSquares(const Eigen::MatrixXd& x, const Eigen::MatrixXd& t, double ridge,
                        Eigen::MatrixXd& S, Eigen::VectorXd& b) {
  const Eigen::Index d = x.rows(), n = x.cols();
  Eigen::MatrixXd x1(d + 1, n);
  x1.topRows(d) = x;
  x1.row(d).setOnes();
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(d + 1, d + 1);
  gram.selfadjointView<Eigen::Lower>().rankUpdate(x1);
  gram = gram.selfadjointView<Eigen::Lower>();
  const double lambda = ridge * gram.trace() / static_cast<double>(d + 1);
  gram.diagonal().array() += lambda;
  const Eigen::MatrixXd coef = gram.ldlt().solve(x1 * t.transpose());  // (d+1) x outputs
  S = coef.topRows(d).transpose();
  b = coef.row(d).transpose();
}

namespace {

void CheckFitInputs(const Mlp& mlp, const Eigen::MatrixXd& x, const Eigen::MatrixXd& t,
                    const Eigen::VectorXd& weights, const FitOptions& options,
                    const std::vector<double>& theta) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("FitMlp: " + error);
  const MlpArchitecture& arch = mlp.architecture();
  if (x.rows() != arch.inputs || t.rows() != arch.outputs || x.cols() != t.cols()) {
    throw std::invalid_argument("FitMlp: data shape does not match the architecture");
  }
  if (weights.size() != 0 && weights.size() != arch.outputs) {
    throw std::invalid_argument("FitMlp: one weight per output expected");
  }
  if (options.warm_start && static_cast<int>(theta.size()) != mlp.num_parameters()) {
    throw std::invalid_argument("FitMlp: warm start with the wrong number of parameters");
  }
}

// A fresh start: hidden weights drawn from `seed`, then (linear_init) the output bias and the
// linear path -- or the one layer of a network without hidden layers -- set by ridge regression.
void InitialTheta(const Mlp& mlp, const Eigen::MatrixXd& x, const Eigen::MatrixXd& t,
                  const FitOptions& options, std::uint64_t seed, std::vector<double>& theta) {
  theta.assign(static_cast<std::size_t>(mlp.num_parameters()), 0.0);
  stats::Rng rng(seed);
  mlp.Initialize([&] { return rng.Uniform(); }, options.output_init_scale, theta.data());
  if (!options.linear_init) return;
  const MlpArchitecture& arch = mlp.architecture();
  Eigen::MatrixXd S;
  Eigen::VectorXd b;
  LinearLeastSquares(x, t, options.ridge, S, b);
  const Mlp::Layer& out = mlp.layers().back();
  Eigen::Map<Eigen::VectorXd>(theta.data() + out.b_offset, arch.outputs) = b;
  if (mlp.skip_offset() >= 0) {
    Eigen::Map<Eigen::MatrixXd>(theta.data() + mlp.skip_offset(), arch.outputs, arch.inputs) = S;
  } else if (arch.hidden.empty()) {
    Eigen::Map<Eigen::MatrixXd>(theta.data() + out.w_offset, arch.outputs, arch.inputs) = S;
  }
}

}  // namespace

FitSummary FitMlp(const Mlp& mlp, const Eigen::MatrixXd& x, const Eigen::MatrixXd& t,
                  const Eigen::VectorXd& weights, const FitOptions& options, std::uint64_t seed,
                  std::vector<double>& theta, const IterationFn& on_iteration) {
  const auto t0 = std::chrono::steady_clock::now();
  CheckFitInputs(mlp, x, t, weights, options, theta);
  if (!options.warm_start) InitialTheta(mlp, x, t, options, seed, theta);
  FitSummary summary = StartSummary(options, mlp.num_parameters(), t.size());
  if (options.minimizer_type == ceres::TRUST_REGION) {
    const Eigen::VectorXd sqrt_w =
        weights.size() ? Eigen::VectorXd(weights.cwiseSqrt()) : Eigen::VectorXd();
    if (UsesPcidLevenbergMarquardt(options)) {
      MlpNormalEquations problem(&mlp, &x, &t, sqrt_w.size() ? &sqrt_w : nullptr, options.l2);
      SolveLevenbergMarquardt(options, on_iteration, problem, theta.data(), summary);
    } else {
      ceres::Problem problem;
      AddBatchResiduals(mlp, x, t, sqrt_w, options, theta, problem);
      SolveTrustRegion(options, on_iteration, problem, summary);
    }
  } else {
    const Eigen::VectorXd* w = weights.size() ? &weights : nullptr;
    ceres::FirstOrderFunction* f =
        options.single_precision
            ? static_cast<ceres::FirstOrderFunction*>(new FloatLeastSquares(
                  &mlp, x, t, w, options.l2, options.batch_size, options.num_threads))
            : new MlpLeastSquaresFunction(&mlp, &x, &t, w, options.l2, options.batch_size);
    const ceres::GradientProblem problem(f);
    SolveLineSearch(options, on_iteration, problem, theta.data(), summary);
  }
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

}  // namespace pcid::predictors
