// The replay check: does PushTEnv reproduce a recorded episode? The episode's first recorded state
// is set on a fresh table (PushTEnv::Reset), its recorded commands are executed one control step
// each, and every frame's state is compared with the recorded one. Each quantity is a maximum over
// the episode's frames:
//   pusher_px  max_t ||p_t - p_t^rec||        (Euclidean, pixels)
//   block_px   max_t ||b_t - b_t^rec||        (the block's body origin, pixels)
//   block_rad  max_t |wrap(th_t - th_t^rec)|  (radians, modulo 2 pi: recorded angles are unwrapped)
// Frame 0 is compared after the setting step, frame t + 1 after command t.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string_view>

#include "eval/physics/pusht.h"

namespace pcid::physics {

// The replay's quantities, in the order of ReplayDeviation::quantity.
inline constexpr std::array<std::string_view, 3> kReplayQuantities = {"pusher_px", "block_px",
                                                                      "block_rad"};

// Where a replayed frame counts as exact, per quantity: the recorded states are float32, so a
// position near 500 px is stored to about 3e-5 px.
inline constexpr std::array<double, 3> kExactReplayTolerance = {1e-3, 1e-3, 1e-5};

struct ReplayQuantity {
  double max = 0;                     // the largest deviation over the episode's frames
  std::int64_t first_exceeding = -1;  // the first frame beyond the tolerance (-1: none)
};

struct ReplayDeviation {
  std::int64_t frames = 0;
  std::array<ReplayQuantity, 3> quantity{};  // kReplayQuantities
  const ReplayQuantity& pusher_px() const { return quantity[0]; }
  const ReplayQuantity& block_px() const { return quantity[1]; }
  const ReplayQuantity& block_rad() const { return quantity[2]; }
  // Every frame within `tolerance` for the block (position and angle).
  bool BlockWithin(double px, double rad) const {
    return block_px().max <= px && block_rad().max <= rad;
  }
};

// `states` is frames x 5 ([pusher x, y, block x, y, angle]); `commands` frames x 2 (the goal
// issued at each frame; the last frame's is not executed). Throws std::invalid_argument for other
// shapes or an empty episode.
ReplayDeviation ReplayEpisode(const Eigen::MatrixXd& states, const Eigen::MatrixXd& commands,
                              const PushTOptions& options = {},
                              const std::array<double, 3>& tolerance = kExactReplayTolerance);

}  // namespace pcid::physics
