#include "predictors/causal_fit.h"

#include <ceres/ceres.h>

#include <chrono>
#include <optional>
#include <stdexcept>

#include "predictors/mlp_cost.h"
#include "predictors/solve.h"
#include "stats/random.h"

namespace pcid::predictors {
namespace {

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

// A fresh start in the mapped coordinates: weights drawn from `seed`, masked to the horizon-causal
// pattern, then (linear_init) each horizon's linear block by ridge regression.
void InitialCausalTheta(const Mlp& mlp, const HorizonLayout& layout, const Eigen::MatrixXd& xf,
                        const Eigen::MatrixXd& t, const std::vector<std::uint8_t>& mask,
                        const FitOptions& options, std::uint64_t seed, std::vector<double>& theta) {
  const int P = mlp.num_parameters();
  theta.assign(static_cast<std::size_t>(P), 0.0);
  stats::Rng rng(seed);
  mlp.Initialize([&] { return rng.Uniform(); }, options.output_init_scale, theta.data());
  for (int i = 0; i < P; ++i) theta[std::size_t(i)] *= mask[std::size_t(i)];
  if (options.linear_init) MaskedLinearInit(mlp, layout, xf, t, options.ridge, theta);
}

// Solves with the masked parameters held at zero (a SubsetManifold over them).
void SolveMasked(const Mlp& mlp, const Eigen::MatrixXd& xf, const Eigen::MatrixXd& t,
                 const Eigen::VectorXd& weights, const std::vector<int>& constant,
                 const FitOptions& options, const IterationFn& on_iteration,
                 std::vector<double>& theta, FitSummary& summary) {
  const int P = mlp.num_parameters();
  if (options.minimizer_type == ceres::TRUST_REGION) {
    const Eigen::VectorXd sqrt_w =
        weights.size() ? Eigen::VectorXd(weights.cwiseSqrt()) : Eigen::VectorXd();
    ceres::Problem problem;
    AddBatchResiduals(mlp, xf, t, sqrt_w, options, theta, problem);
    if (!constant.empty())
      problem.SetManifold(theta.data(), new ceres::SubsetManifold(P, constant));
    SolveTrustRegion(options, on_iteration, problem, summary);
  } else {
    const ceres::GradientProblem problem(
        new MlpLeastSquaresFunction(&mlp, &xf, &t, weights.size() ? &weights : nullptr, options.l2,
                                    options.batch_size),
        new ceres::SubsetManifold(P, constant));
    SolveLineSearch(options, on_iteration, problem, theta.data(), summary);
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
    InitialCausalTheta(mlp, layout, xf, t, mask, options, seed, theta);
  }
  FitSummary summary = StartSummary(options, mlp.num_parameters(), t.size());
  SolveMasked(mlp, xf, t, weights, ConstantIndices(mask), options, on_iteration, theta, summary);
  if (map) FoldInputMap(mlp, *map, theta);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

}  // namespace pcid::predictors
