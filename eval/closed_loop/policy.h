// The proposing policy of the closed-loop protocol: nearest-neighbour action chunks over the train
// episodes of PushT's full-state configuration (pusher x, y, block x, y, angle; commands are the
// pusher's position goals).
//
// Given an observed state o, the policy finds the train frame t whose state is nearest to o in the
// feature space
//
//   phi(z) = [p_x / s_p, p_y / s_p, b_x / s_b, b_y / s_b, cos(theta), sin(theta)]
//
// (s_p, s_b the train standard deviations of the pusher's and the block's coordinates, pooled over
// x and y; the angle enters through its unit vector, so 0 and 2 pi are one angle) and returns the
// demonstrator's next H commands from that frame, carried to the current pusher position:
//
//   c_k = o_p + (a_{t+k} - z_{t,p}),  k = 0 .. H - 1      (a_{t+k} = the episode's last command
//                                                          past its end)
//
// Why this class: it needs no fit beyond the index, it is deterministic (ties go to the first
// frame in episode order), its chunks are demonstrator commands (so proposals stay on the data's
// manifold in distribution and leave it under shift, which is what the monitors are judged on),
// and it is what a diffusion or ACT policy approximates with a learned model. Averaging the chunks
// of several neighbours, weighting the pusher or the angle more, and absolute instead of
// pusher-relative commands all succeeded less often on the real replay. It does not
// generalise beyond the demonstrations' states, and it knows nothing of contact: a chunk is
// executed open loop for n_exec steps whatever the block does.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "eval/data/dataset.h"

namespace pcid::eval {

// What a policy proposes at one control step: K commands (position goals, data units) and,
// optionally, the K + 1 states it predicts for them (the first the current observation); without
// states, pcid's ensemble-mean rollout predicts them (eq. 22). A sampling policy also returns the
// decision's N command samples (sample 0 equal to `commands`, the one executed): the closed loop
// scores the sample-based channels on them (decision_channels.h) and stores none but sample 0.
struct PolicyProposal {
  Eigen::MatrixXd commands;               // K x 2
  std::optional<Eigen::MatrixXd> states;  // (K + 1) x 5
  std::vector<Eigen::MatrixXd> samples;   // N x (K x 2), or empty for one chunk per decision
};

// A proposing policy of the closed loop: pcid's nearest-chunk policy, or a user's (from Python,
// python/closed_loop_binding.cc).
class ProposingPolicy {
 public:
  virtual ~ProposingPolicy() = default;
  // `history`: the observations at each proposal so far, one row per proposal (every n_exec
  // control steps; data units, 5 columns), the last row the current observation.
  virtual PolicyProposal ProposeChunk(const Eigen::Ref<const Eigen::MatrixXd>& history) const = 0;
  // The same with the last command issued to the pusher (data units; none before the first
  // proposal), for a policy that conditions on it (the goal the pusher is chasing carries its
  // motion, which one observation does not). The closed loop calls this; by default it is
  // ProposeChunk(history).
  virtual PolicyProposal ProposeAfter(const Eigen::Ref<const Eigen::MatrixXd>& history,
                                      const std::optional<Eigen::Vector2d>& last_command) const {
    (void)last_command;
    return ProposeChunk(history);
  }
  // Stored as closed_loop_episodes.policy.
  virtual std::string Name() const = 0;
  // False when calls must not overlap (one episode at a time: a policy with state, or an
  // interpreter's).
  virtual bool ConcurrentCalls() const { return true; }
};

// The episode reflected across the goal T's axis of symmetry (the line through (256, 256) along
// its stem, at 3 pi / 4): pusher, block and commands mirrored, the block angle theta -> pi / 2 -
// theta. The goal pose maps to itself. PushT's physics is mirror symmetric up to its contact
// solver's order of operations: mirrored 8-step windows of the replay end within 2 px of the
// original's mirror image, most of them within 1e-3 px (tests/runner/closed_loop_test.cc).
Episode MirrorAcrossGoalAxis(const Episode& e);

// The demonstrations a PushT policy learns from: `train` and, with `mirrored`, each episode's
// mirror image (MirrorAcrossGoalAxis), with their frame count in *frames. Throws
// std::invalid_argument naming `policy` for another layout than PushT's full state or no frame.
std::vector<Episode> PolicyDemonstrations(const std::vector<Episode>& train, bool mirrored,
                                          const std::string& policy, std::int64_t* frames);

class NearestChunkPolicy : public ProposingPolicy {
 public:
  // Indexes every frame of `train` (states of 5 columns, commands of 2) that starts a chunk; throws
  // std::invalid_argument for another layout, chunk < 1 or no frame.
  // With `mirrored`, also every train episode's mirror image across the goal T's axis of
  // symmetry (MirrorAcrossGoalAxis): the goal and the physics are symmetric under it, so a
  // mirrored demonstration is one the demonstrator could have given.
  NearestChunkPolicy(const std::vector<Episode>& train, int chunk, bool mirrored = false);

  // The chunk for observed state `observed` (5 numbers, data units): chunk x 2 commands.
  Eigen::MatrixXd Propose(const Eigen::Ref<const Eigen::VectorXd>& observed) const;

  // Propose(the history's last row), states left to the world model.
  PolicyProposal ProposeChunk(const Eigen::Ref<const Eigen::MatrixXd>& history) const override;
  std::string Name() const override { return "nearest_chunk"; }

  int chunk() const { return chunk_; }
  Eigen::Index frames() const { return features_.rows(); }

 private:
  Eigen::RowVectorXd Features(const Eigen::Ref<const Eigen::VectorXd>& z) const;

  int chunk_;
  double pusher_scale_ = 1.0, block_scale_ = 1.0;
  Eigen::MatrixXd features_;             // frames x 6
  std::vector<Eigen::MatrixXd> chunks_;  // per frame: chunk x 2 offsets a_{t+k} - z_{t,p}
};

}  // namespace pcid::eval
