#include "predictors/causal_fit.h"

#include <ceres/ceres.h>

#include <chrono>
#include <optional>
#include <stdexcept>

#include "predictors/mlp_cost.h"
#include "stats/random.h"

namespace pcid::predictors {
namespace {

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

template <typename CeresOptions>
void CommonOptions(const FitOptions& o, StopCallback* callback, CeresOptions& so) {
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = o.function_tolerance;
  so.gradient_tolerance = o.gradient_tolerance;
  so.parameter_tolerance = o.parameter_tolerance;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.callbacks.push_back(callback);
}

template <typename CeresSummary>
void Copy(const CeresSummary& s, FitSummary& out) {
  out.iterations = static_cast<int>(s.iterations.size()) - 1;
  out.initial_cost = s.initial_cost;
  out.final_cost = s.final_cost;
  out.termination = ceres::TerminationTypeToString(s.termination_type);
  out.message = s.message;
}

// Each horizon's output block regressed on z~_0 and its first h commands (ridge as FitMlp's).
void MaskedLinearInit(const Mlp& mlp, const HorizonLayout& s, const Eigen::MatrixXd& x,
                      const Eigen::MatrixXd& t, double ridge, std::vector<double>& theta) {
  const Mlp::Layer& out = mlp.layers().back();
  const bool hidden = !mlp.architecture().hidden.empty();
  const int skip = mlp.skip_offset();
  if (skip < 0 && hidden) return;  // no linear map to start from
  const int O = s.outputs();
  Eigen::MatrixXd S;
  Eigen::VectorXd b;
  for (int h = 1; h <= s.horizon; ++h) {
    const int features = s.state_dim + h * s.command_dim, row = (h - 1) * s.state_dim;
    LinearLeastSquares(x.topRows(features), t.middleRows(row, s.state_dim), ridge, S, b);
    Eigen::Map<Eigen::VectorXd>(theta.data() + out.b_offset, O).segment(row, s.state_dim) = b;
    const int at = skip >= 0 ? skip : out.w_offset;
    Eigen::Map<Eigen::MatrixXd> M(theta.data() + at, O, s.inputs());
    M.block(row, 0, s.state_dim, features) = S;
  }
}

// The affine input map x' = M x + m the fit works in: every command coordinate taken relative to
// the matching state coordinate of z~_0 when commands are goals of the states (d_a = d_z), then
// every input centred and scaled by its train standard deviation. M mixes a command input only
// with z~_0 (degree 0), so the causal mask is the same in both coordinates.
struct InputMap {
  Eigen::MatrixXd M;
  Eigen::VectorXd m;
};

InputMap FitInputMap(const HorizonLayout& s, const Eigen::MatrixXd& x) {
  const int n_in = s.inputs();
  Eigen::MatrixXd R = Eigen::MatrixXd::Identity(n_in, n_in);
  if (s.command_dim == s.state_dim) {
    for (int i = 0; i < s.horizon; ++i) {
      for (int c = 0; c < s.command_dim; ++c) R(s.state_dim + i * s.command_dim + c, c) = -1.0;
    }
  }
  const Eigen::MatrixXd rel = R * x;
  const Eigen::VectorXd mean = rel.rowwise().mean();
  const Eigen::VectorXd sd =
      ((rel.colwise() - mean).array().square().rowwise().mean().sqrt() + 1e-12).matrix();
  InputMap map;
  map.M = sd.cwiseInverse().asDiagonal() * R;
  map.m = -mean.cwiseQuotient(sd);
  return map;
}

// Theta of the network on x' = M x + m rewritten for x: W_1 <- W_1 M, b_1 <- b_1 + W_1 m, and the
// linear path S <- S M with b_L <- b_L + S m. Zeros of the mask stay zero.
void FoldInputMap(const Mlp& mlp, const InputMap& map, std::vector<double>& theta) {
  const int n_in = mlp.architecture().inputs, O = mlp.architecture().outputs;
  auto fold = [&](int w_offset, int rows, int b_offset) {
    Eigen::Map<Eigen::MatrixXd> W(theta.data() + w_offset, rows, n_in);
    Eigen::Map<Eigen::VectorXd> b(theta.data() + b_offset, rows);
    b += W * map.m;
    const Eigen::MatrixXd folded = W * map.M;
    W = folded;
  };
  const Mlp::Layer& first = mlp.layers().front();
  fold(first.w_offset, first.out, first.b_offset);
  if (mlp.skip_offset() >= 0) fold(mlp.skip_offset(), O, mlp.layers().back().b_offset);
}

std::vector<int> ConstantIndices(const std::vector<std::uint8_t>& mask) {
  std::vector<int> out;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) out.push_back(static_cast<int>(i));
  }
  return out;
}

void CheckInputs(const Mlp& mlp, const HorizonLayout& layout, const Eigen::MatrixXd& x,
                 const Eigen::MatrixXd& t, const Eigen::VectorXd& weights,
                 const FitOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("FitHorizonCausalMlp: " + error);
  const MlpArchitecture& a = mlp.architecture();
  if (a.inputs != layout.inputs() || a.outputs != layout.outputs() || x.rows() != a.inputs ||
      t.rows() != a.outputs || x.cols() != t.cols()) {
    throw std::invalid_argument("FitHorizonCausalMlp: data shape does not match the layout");
  }
  if (weights.size() != 0 && weights.size() != a.outputs) {
    throw std::invalid_argument("FitHorizonCausalMlp: one weight per output expected");
  }
}

}  // namespace

FitSummary FitHorizonCausalMlp(const Mlp& mlp, const HorizonLayout& layout,
                               const Eigen::MatrixXd& x, const Eigen::MatrixXd& t,
                               const Eigen::VectorXd& weights, const FitOptions& options,
                               std::uint64_t seed, std::vector<double>& theta,
                               const IterationFn& on_iteration) {
  const auto t0 = std::chrono::steady_clock::now();
  CheckInputs(mlp, layout, x, t, weights, options);
  const int P = mlp.num_parameters();
  const std::vector<std::uint8_t> mask = HorizonCausalMask(mlp, layout);
  // A fresh fit works on the mapped inputs and folds the map back at the end.
  std::optional<InputMap> map;
  Eigen::MatrixXd mapped;
  if (!options.warm_start) {
    map = FitInputMap(layout, x);
    mapped = (map->M * x).colwise() + map->m;
  }
  const Eigen::MatrixXd& xf = map ? mapped : x;
  if (options.warm_start) {
    if (!IsHorizonCausal(mlp, theta, layout)) {
      throw std::invalid_argument("FitHorizonCausalMlp: warm start is not horizon-causal");
    }
  } else {
    theta.assign(static_cast<std::size_t>(P), 0.0);
    stats::Rng rng(seed);
    mlp.Initialize([&] { return rng.Uniform(); }, options.output_init_scale, theta.data());
    for (int i = 0; i < P; ++i) theta[std::size_t(i)] *= mask[std::size_t(i)];
    if (options.linear_init) MaskedLinearInit(mlp, layout, xf, t, options.ridge, theta);
  }
  FitSummary summary;
  summary.minimizer = MinimizerLabel(options);
  summary.num_parameters = P;
  summary.num_residuals = t.size();
  StopCallback callback(on_iteration);
  const std::vector<int> constant = ConstantIndices(mask);
  const Eigen::VectorXd sqrt_w =
      weights.size() ? Eigen::VectorXd(weights.cwiseSqrt()) : Eigen::VectorXd();
  if (options.minimizer_type == ceres::TRUST_REGION) {
    ceres::Problem problem;
    for (Eigen::Index begin = 0; begin < x.cols(); begin += options.batch_size) {
      const Eigen::Index m = std::min<Eigen::Index>(options.batch_size, x.cols() - begin);
      problem.AddResidualBlock(
          new MlpBatchCost(&mlp, xf.middleCols(begin, m), t.middleCols(begin, m),
                           weights.size() ? &sqrt_w : nullptr),
          nullptr, theta.data());
    }
    if (options.l2 > 0) problem.AddResidualBlock(new L2Cost(P, options.l2), nullptr, theta.data());
    if (!constant.empty())
      problem.SetManifold(theta.data(), new ceres::SubsetManifold(P, constant));
    ceres::Solver::Options so;
    so.trust_region_strategy_type = options.trust_region_strategy_type;
    so.linear_solver_type = options.linear_solver_type;
    so.num_threads = options.num_threads;
    CommonOptions(options, &callback, so);
    ceres::Solver::Summary s;
    ceres::Solve(so, &problem, &s);
    Copy(s, summary);
  } else {
    ceres::GradientProblem problem(
        new MlpLeastSquaresFunction(&mlp, &xf, &t, weights.size() ? &weights : nullptr, options.l2,
                                    options.batch_size),
        new ceres::SubsetManifold(P, constant));
    ceres::GradientProblemSolver::Options so;
    so.line_search_direction_type = options.line_search_direction_type;
    so.max_lbfgs_rank = options.lbfgs_rank;
    CommonOptions(options, &callback, so);
    ceres::GradientProblemSolver::Summary s;
    ceres::Solve(so, problem, theta.data(), &s);
    Copy(s, summary);
  }
  if (map) FoldInputMap(mlp, *map, theta);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

}  // namespace pcid::predictors
