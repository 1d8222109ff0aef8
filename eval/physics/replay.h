// The replay check: does PushTEnv reproduce a recorded episode? The episode's table is started
// (StartEpisode: from its first recorded state, or from the reset state it was recorded from), its
// recorded commands are executed one control step each, and every frame's state is compared with
// the recorded one. Each quantity is a maximum over
// the episode's frames:
//   pusher_px  max_t ||p_t - p_t^rec||        (Euclidean, pixels)
//   block_px   max_t ||b_t - b_t^rec||        (the block's body origin, pixels)
//   block_rad  max_t |wrap(th_t - th_t^rec)|  (radians, modulo 2 pi: recorded angles are unwrapped)
// Frame 0 is compared after the setting step, frame t + 1 after command t.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "eval/physics/pusht.h"

namespace pcid::physics {

// The replay's quantities, in the order of ReplayDeviation::quantity.
inline constexpr std::array<std::string_view, 3> kReplayQuantities = {"pusher_px", "block_px",
                                                                      "block_rad"};

// Where a replayed frame counts as exact, per quantity: the recorded states are float32, so a
// position near 500 px is stored to about 3e-5 px.
inline constexpr std::array<double, 3> kExactReplayTolerance = {1e-3, 1e-3, 1e-5};

// How an episode's table is started.
//   first_frame  the first recorded state, set by PushTEnv::Reset (angle before position).
//   reset_seed   ResetState(episode id) set in the reference's legacy order (position before
//                angle): diffusion_policy's recorder began episode i from seed i. The recorded
//                first frame is that state stored in float32; starting from the seed's state
//                recovers the double-precision original, which the first frame has lost.
//   auto         reset_seed where its state reproduces the recorded first frame within the exact
//                tolerances, else first_frame (episode ids that are not seeds fall back).
enum class InitialState { kFirstFrame, kResetSeed, kAuto };
std::string_view InitialStateName(InitialState s);  // "first_frame" | "reset_seed" | "auto"
std::optional<InitialState> ParseInitialState(std::string_view name);

// Starts `env` on a fresh table for the episode with id `episode` and recorded first frame
// `first_frame` ([pusher x, y, block x, y, angle]); returns the start used (auto resolved).
// Throws std::invalid_argument for reset_seed with an id outside [0, 2^32 - 1].
InitialState StartEpisode(PushTEnv& env, std::int64_t episode, const PushTState& first_frame,
                          InitialState mode);

struct ReplayQuantity {
  double max = 0;                     // the largest deviation over the episode's frames
  std::int64_t first_exceeding = -1;  // the first frame beyond the tolerance (-1: none)
};

struct ReplayDeviation {
  std::int64_t frames = 0;
  InitialState start = InitialState::kFirstFrame;  // as StartEpisode resolved it
  std::array<ReplayQuantity, 3> quantity{};        // kReplayQuantities
  const ReplayQuantity& pusher_px() const { return quantity[0]; }
  const ReplayQuantity& block_px() const { return quantity[1]; }
  const ReplayQuantity& block_rad() const { return quantity[2]; }
  // Every frame within `tolerance` for the block (position and angle).
  bool BlockWithin(double px, double rad) const {
    return block_px().max <= px && block_rad().max <= rad;
  }
};

struct ReplayOptions {
  PushTOptions physics;
  InitialState start = InitialState::kFirstFrame;
  std::int64_t episode = 0;  // the episode's id (its reset seed, for reset_seed and auto)
  std::array<double, 3> tolerance = kExactReplayTolerance;
};

// `states` is frames x 5 ([pusher x, y, block x, y, angle]); `commands` frames x 2 (the goal
// issued at each frame; the last frame's is not executed). Throws std::invalid_argument for other
// shapes or an empty episode.
ReplayDeviation ReplayEpisode(const Eigen::MatrixXd& states, const Eigen::MatrixXd& commands,
                              const ReplayOptions& options = {});

}  // namespace pcid::physics
