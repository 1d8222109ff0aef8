// A generative action-chunk policy: conditional flow matching (predictors/flow_matching.h) over
// chunks of K position goals, conditioned on the current observation of PushT's full state.
//
// Condition (10 features, each standardized by its train mean and standard deviation):
//
//   phi(o, g) = [p_x, p_y, b_x, b_y, cos(theta), sin(theta), R(-theta) (p - b), g - p]
//
// (p the pusher, b the block's position, theta its angle; R(-theta) (p - b) is the pusher in the
// block's frame, where the contact geometry is; g the last goal issued, p itself before the first:
// the goal the pusher chases carries its motion, which one observation does not -- on the
// replay, a linear map from g - p predicts the next goal within 8.7 px RMS, against 27.7 px
// without it). Sample (2K numbers, each standardized by its
// train mean and standard deviation): the chunk's goals relative to the pusher,
//
//   x = [c_0 - p, c_1 - p, ..., c_{K-1} - p]      (row k of the chunk at entries 2k, 2k + 1)
//
// fitted on every train frame t with c_k = a_{t+k} (the episode's last command past its end), as
// the nearest-chunk policy indexes them (eval/closed_loop/policy.h). One decision draws N samples
// from N(0, I) noise carried by S Euler steps; sample 0 is executed, so N = 1 is the cheapest
// policy and N > 1 gives the sample-based channels their spread. The noise of a decision comes
// from the policy's seed and the bits of the observation, so a decision is the same whichever
// thread makes it and in whatever order.
//
// What it supports: a policy that generalises between demonstrations (the nearest-chunk policy
// only copies them) with a spread of samples per decision. What it does not establish: that a
// chunk is feasible -- the model knows nothing of contact or of the physics beyond what the
// demonstrations show. Its states are pcid's world-model rollout (eq. 22) in action mode, and its
// own prediction in joint mode (each sample then also carries the K states after the observation,
// Diffuser-style), which the closed loop then checks against the physics.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "eval/closed_loop/policy.h"
#include "eval/monitor/models.h"
#include "predictors/flow_matching.h"

namespace pcid::eval {

inline constexpr int kFlowPolicyConditions = 10;
// The coordinates of one chunk step in joint mode: the goal (2), then the next state's pusher
// (2), block position (2) and angle (1), each as an offset from the observation.
inline constexpr int kFlowJointCoordinates = 7;

// phi(o, g) before standardization, for an observation of 5 numbers and the last goal g.
Eigen::VectorXd FlowPolicyFeatures(const Eigen::Ref<const Eigen::VectorXd>& observation,
                                   const Eigen::Vector2d& last_goal);

// The raw training pairs of every frame of `train` (and each episode's mirror image across the
// goal axis, with `mirrored`), unstandardized: conditions (10 x n, the last goal of frame t being
// a_{t-1}, p_0 at t = 0) and samples (C K x n, C = 2 or in joint mode 7: goal k's offset from the
// pusher at rows C k, C k + 1, and in joint mode state t + k + 1's offset from state t at rows
// C k + 2 .. C k + 6, the episode's last state past its end).
struct FlowPolicyData {
  Eigen::MatrixXd conditions, samples;
};
FlowPolicyData FlowPolicyTrainingData(const std::vector<Episode>& train, int chunk, bool mirrored,
                                      bool joint = false);

// The chunk's basis: the first B functions of the orthonormal DCT-II over K steps, as columns
// (K x B), Q_{k,j} = sqrt((j ? 2 : 1) / K) cos(pi (k + 1/2) j / K). A demonstrator's chunk of 32
// goals is smooth: 8 coefficients per axis reconstruct the replay's chunks within 3.6 px RMS, 12
// within 2.1 px (of 83 px RMS offsets). Throws std::invalid_argument unless 1 <= B <= K.
Eigen::MatrixXd ChunkBasis(int chunk, int coefficients);

// What the policy needs to sample: the velocity network and both standardizations.
struct FlowPolicyModel {
  int chunk = 0;  // K
  // B: the flow's samples are B DCT coefficients per axis of the goals' offsets (2B numbers:
  // x's, then y's); 0: the 2K offsets themselves.
  int coefficients = 0;
  int steps = 10;          // S, Euler steps per sample
  int samples = 1;         // N, samples per decision
  std::uint64_t seed = 0;  // the decisions' noise
  // The noise's standard deviation at t = 0 (1: the fitted flow; below 1 a lower-temperature
  // draw, nearer the flow's mode).
  double noise_scale = 1.0;
  // Joint mode (Diffuser's): each sample is the chunk's goals and the K states after them, so the
  // proposal's states are the policy's own prediction; otherwise the goals alone.
  bool joint = false;
  NetModel net;  // 10 + SampleDims() + 5 inputs, SampleDims() outputs
  Eigen::VectorXd condition_mean, condition_scale;                       // 10
  Eigen::VectorXd sample_mean, sample_scale;                             // SampleDims()
  int Coordinates() const { return joint ? kFlowJointCoordinates : 2; }  // C
  int SampleDims() const { return (coefficients > 0 ? coefficients : chunk) * Coordinates(); }
  predictors::FlowShape shape() const { return {kFlowPolicyConditions, SampleDims()}; }
  // Sizes that agree with the network, steps, samples >= 1, positive finite scales.
  bool IsValid(std::string* error) const;
};

// The model as JSON (format "pcid.flow_policy", version 1; doubles written to round-trip exactly),
// and back: ParseFlowPolicyJson throws std::invalid_argument naming `where` and the field for a
// malformed or invalid model.
std::string FlowPolicyJson(const FlowPolicyModel& model);
FlowPolicyModel ParseFlowPolicyJson(const std::string& text, const std::string& where);

// The training samples (C K offsets per column, as FlowPolicyTrainingData's) in the model's sample
// space (SampleDims() x n: B DCT coefficients of each coordinate in turn), and one sample back to
// its K x C offsets (goal offsets in columns 0, 1; in joint mode the states' in columns 2 .. 6).
Eigen::MatrixXd EncodeChunks(const FlowPolicyModel& model, const Eigen::MatrixXd& offsets);
Eigen::MatrixXd DecodeChunk(const FlowPolicyModel& model,
                            const Eigen::Ref<const Eigen::VectorXd>& x);

// Sets the standardizations of `model` to the data's means and standard deviations (each floored
// at 1e-3 of the largest of its kind) and returns the data standardized by them.
FlowPolicyData StandardizeFlowPolicyData(const FlowPolicyData& raw, FlowPolicyModel& model);

// One decision's samples in data units: command chunks (K x 2 each) and, in joint mode, the
// states each predicts ((K + 1) x 5, row 0 the observation); sample 0 is executed.
struct FlowDecision {
  std::vector<Eigen::MatrixXd> commands, states;
};

class FlowChunkPolicy : public ProposingPolicy {
 public:
  // Throws std::invalid_argument for a model that is not IsValid.
  explicit FlowChunkPolicy(FlowPolicyModel model);

  // The decision's N samples for `observation` (5 numbers, data units) after the last goal
  // `last_goal`: one chunk x 2 matrix of goals (data units) per sample, sample 0 the one executed.
  std::vector<Eigen::MatrixXd> SampleChunks(const Eigen::Ref<const Eigen::VectorXd>& observation,
                                            const Eigen::Vector2d& last_goal, int samples) const;
  // The same with the states of each sample in joint mode.
  FlowDecision Sample(const Eigen::Ref<const Eigen::VectorXd>& observation,
                      const Eigen::Vector2d& last_goal, int samples) const;

  // ProposeAfter with no last goal (the pusher's own position stands in).
  PolicyProposal ProposeChunk(const Eigen::Ref<const Eigen::MatrixXd>& history) const override;
  PolicyProposal ProposeAfter(const Eigen::Ref<const Eigen::MatrixXd>& history,
                              const std::optional<Eigen::Vector2d>& last_command) const override;
  // "flow_matching", or "flow_matching_joint" in joint mode (closed_loop_episodes.policy and
  // windows.source: which model produced the proposal's states).
  std::string Name() const override {
    return model_.joint ? "flow_matching_joint" : "flow_matching";
  }
  const FlowPolicyModel& model() const { return model_; }

 private:
  FlowPolicyModel model_;
};

}  // namespace pcid::eval
