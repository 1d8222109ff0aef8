// Horizon-causal networks for the tests of their structure (tests/predictors/causal_test.cc) and
// of d_consist (tests/monitor/audit_test.cc): a small layout, a random network of it whose
// structurally-zero weights are zero, and one horizon's block of its output.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <utility>
#include <vector>

#include "predictors/activation.h"
#include "predictors/causal_mlp.h"
#include "predictors/mlp.h"
#include "stats/random.h"

namespace pcid::testing {

inline constexpr int kDz = 2, kDa = 2, kK = 8;

inline const predictors::HorizonLayout kLayout{kDz, kDa, kK};

// A random network of the layout whose structurally-zero weights are zero.
inline std::vector<double> CausalTheta(const predictors::Mlp& mlp, std::uint64_t seed) {
  stats::Rng rng(seed);
  std::vector<double> theta(std::size_t(mlp.num_parameters()));
  for (double& t : theta) t = rng.Uniform() * 2 - 1;
  const std::vector<std::uint8_t> mask = predictors::HorizonCausalMask(mlp, kLayout);
  for (std::size_t i = 0; i < theta.size(); ++i) theta[i] *= mask[i];
  return theta;
}

inline predictors::Mlp CausalMlp(std::vector<int> hidden, bool skip) {
  return predictors::Mlp(predictors::MlpArchitecture{
      kLayout.inputs(), std::move(hidden), kLayout.outputs(), predictors::Activation::kTanh, skip});
}

// phi_h's block of the output for input x.
inline Eigen::VectorXd Block(const predictors::Mlp& mlp, const std::vector<double>& theta,
                             const Eigen::VectorXd& x, int h) {
  Eigen::MatrixXd y(kLayout.outputs(), 1);
  predictors::Mlp::Workspace ws;
  mlp.Predict(theta.data(), x, y, ws);
  return y.col(0).segment(kDz * (h - 1), kDz);
}

}  // namespace pcid::testing
