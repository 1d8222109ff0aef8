// Fitting the variable-horizon direct predictor phi_h (eq. 1; causal_mlp.h) in Ceres: the same
// horizon-weighted least-squares problem as the fixed-horizon direct predictor (eq. 21),
//
//   F(theta) = 1/2 sum_b sum_{h=1..K} sum_j w_h (g(x_b; theta)_{h,j} - (z~^b_h - z~^b_0)_j)^2
//              + (l2 / 2) ||theta||^2,     x_b = (z~^b_0, a~^b_0, .., a~^b_{K-1}),
//
// with every structurally-zero weight of the horizon-causal mask held at zero by a
// ceres::SubsetManifold on the one parameter block, so that block h of g(x_b) is phi_h(z~^b_0,
// a~^b_{0:h-1}) - z~^b_0 throughout the fit. The residuals and gradients are the existing cost
// functions' (mlp_cost.h): MlpBatchCost for the trust-region minimizer, MlpLeastSquaresFunction
// for line search. The start is the masked least-squares linear map: each horizon's block
// regressed on z~_0 and its own first h commands only (then the hidden units fit what it leaves).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "predictors/causal_mlp.h"
#include "predictors/fit.h"

namespace pcid::predictors {

// As FitMlp (fit.h), for a network of `layout`'s shape; the fitted theta satisfies
// IsHorizonCausal. options.warm_start needs a causal theta. Throws std::invalid_argument for
// options that are not IsValid, data of the wrong shape or a non-causal warm start.
FitSummary FitHorizonCausalMlp(const Mlp& mlp, const HorizonLayout& layout,
                               const Eigen::MatrixXd& x, const Eigen::MatrixXd& t,
                               const Eigen::VectorXd& weights, const FitOptions& options,
                               std::uint64_t seed, std::vector<double>& theta,
                               const IterationFn& on_iteration = {});

}  // namespace pcid::predictors
