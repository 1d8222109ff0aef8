// Fitting the flow-matching chunk policy (eval/closed_loop/flow_policy.h) on a run's train
// episodes: the pairs of every train frame (and its mirror image), a seeded draw of `frames` of
// them, standardized, then the flow-matching least-squares problem with its draws fixed
// (predictors/flow_matching_fit.h) in Ceres. Deterministic for a seed: the frame draw, the noise
// and time draws and the initial weights all derive from it, and the fit's objective is summed in
// a fixed order whatever the thread count.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "eval/closed_loop/flow_policy.h"
#include "predictors/flow_matching_fit.h"

namespace pcid::eval {

// The name its fit is stored under (fits.predictor, fitted_models.predictor).
inline constexpr std::string_view kFlowPolicyPredictor = "flow_policy";

// What a sample of the flow policy is: the chunk's goals ("action": the proposal's states are the
// world model's rollout), or the goals and the K states after them ("joint": the policy's own).
enum class FlowPolicyMode { kAction, kJoint };
const char* FlowPolicyModeToString(FlowPolicyMode mode);  // "action" | "joint"
bool StringToFlowPolicyMode(std::string text, FlowPolicyMode* mode);

struct FlowPolicyOptions {
  FlowPolicyMode mode = FlowPolicyMode::kAction;
  std::vector<int> hidden = {256, 256};
  std::string activation = "silu";  // "tanh" | "silu"
  std::int64_t frames = 16384;      // train frames drawn for the fit (0: every frame)
  bool mirror = true;               // also each train episode's mirror image across the goal axis
  int coefficients = 8;             // B DCT coefficients per axis (0: the K goals themselves)
  int steps = 10;                   // S, Euler steps per sample
  int samples = 4;                  // N, samples per decision (a_var needs 2 or more)
  double noise_scale = 1.0;         // the sampling noise's standard deviation
  // Ceres' L-BFGS on the fixed-draw least-squares problem, in single precision, capped at 460
  // iterations (about 4.5 min here). Adam on the same pairs (minimizer "adam") reached a 5 %
  // lower cost in the same time but a weaker policy in closed loop (docs/closed_loop.md, "The
  // flow-matching policy"), so Ceres stays the default.
  predictors::FlowMatchingOptions fit = [] {
    predictors::FlowMatchingOptions f;
    f.fit.max_iterations = 460;
    f.fit.single_precision = true;
    f.adam.epochs = 150;
    return f;
  }();
  bool IsValid(std::string* error) const;
  bool operator==(const FlowPolicyOptions&) const = default;
};

FlowPolicyModel FitFlowPolicy(const std::vector<Episode>& train, int chunk,
                              const FlowPolicyOptions& options, std::uint64_t seed,
                              predictors::FitSummary* summary = nullptr,
                              const predictors::IterationFn& on_iteration = {});

}  // namespace pcid::eval
