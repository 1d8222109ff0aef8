#include "eval/protocol/policy_training.h"

#include <cmath>
#include <numeric>
#include <stdexcept>

#include "stats/random.h"

namespace pcid::eval {
namespace {

// A seeded draw of `frames` columns without replacement (every column for 0 or more than there
// are), kept in their original order.
FlowPolicyData DrawFrames(const FlowPolicyData& all, std::int64_t frames, std::uint64_t seed) {
  const Eigen::Index n = all.conditions.cols();
  if (frames <= 0 || frames >= n) return all;
  std::vector<Eigen::Index> index(static_cast<std::size_t>(n));
  std::iota(index.begin(), index.end(), Eigen::Index{0});
  stats::Rng rng(seed);
  for (Eigen::Index i = 0; i < frames; ++i) {  // a partial Fisher-Yates shuffle
    std::swap(index[static_cast<std::size_t>(i)],
              index[static_cast<std::size_t>(rng.UniformInt(i, n - 1))]);
  }
  index.resize(static_cast<std::size_t>(frames));
  std::sort(index.begin(), index.end());
  FlowPolicyData out;
  out.conditions = all.conditions(Eigen::all, index);
  out.samples = all.samples(Eigen::all, index);
  return out;
}

}  // namespace

bool FlowPolicyOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = "flow policy: " + what;
    return false;
  };
  for (int w : hidden) {
    if (w < 1) return fail("hidden widths must be >= 1");
  }
  if (!predictors::ParseActivation(activation)) return fail("activation must be tanh or silu");
  if (frames < 0) return fail("frames must be >= 0");
  if (steps < 1 || samples < 1) return fail("steps and samples must be >= 1");
  if (coefficients < 0) return fail("coefficients must be >= 0");
  if (!(noise_scale > 0) || !std::isfinite(noise_scale)) return fail("noise_scale must be > 0");
  return fit.IsValid(error);
}

const char* FlowPolicyModeToString(FlowPolicyMode mode) {
  return mode == FlowPolicyMode::kJoint ? "joint" : "action";
}

bool StringToFlowPolicyMode(std::string text, FlowPolicyMode* mode) {
  for (FlowPolicyMode m : {FlowPolicyMode::kAction, FlowPolicyMode::kJoint}) {
    if (text == FlowPolicyModeToString(m)) {
      *mode = m;
      return true;
    }
  }
  return false;
}

FlowPolicyModel FitFlowPolicy(const std::vector<Episode>& train, int chunk,
                              const FlowPolicyOptions& options, std::uint64_t seed,
                              predictors::FitSummary* summary,
                              const predictors::IterationFn& on_iteration) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument(error);
  FlowPolicyModel model;
  model.chunk = chunk;
  model.steps = options.steps;
  model.samples = options.samples;
  model.coefficients = options.coefficients;
  model.noise_scale = options.noise_scale;
  model.joint = options.mode == FlowPolicyMode::kJoint;
  model.seed = stats::DeriveSeed(seed, {stats::Tag("flow_policy_noise")});
  FlowPolicyData raw =
      DrawFrames(FlowPolicyTrainingData(train, chunk, options.mirror, model.joint), options.frames,
                 stats::DeriveSeed(seed, {stats::Tag("flow_policy_frames")}));
  raw.samples = EncodeChunks(model, raw.samples);
  const FlowPolicyData data = StandardizeFlowPolicyData(raw, model);
  const predictors::FlowShape shape = model.shape();
  model.net.mlp = predictors::Mlp(predictors::MlpArchitecture{
      shape.Inputs(), options.hidden, shape.dims, *predictors::ParseActivation(options.activation),
      /*linear_skip=*/true});
  const predictors::FitSummary s = predictors::FitFlowMatching(
      model.net.mlp, shape, data.conditions, data.samples, options.fit,
      stats::DeriveSeed(seed, {stats::Tag("flow_policy_fit")}), model.net.theta, on_iteration);
  if (summary) *summary = s;
  return model;
}

}  // namespace pcid::eval
