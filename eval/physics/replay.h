// The replay check: does PushTEnv reproduce a recorded episode? The episode's first recorded state
// is set on a fresh table (PushTEnv::Reset), its recorded commands are executed one control step
// each, and every frame's state is compared with the recorded one. The deviations are maxima over
// the episode's frames, per coordinate group:
//   pusher_px  max_t ||p_t - p_t^rec||      (Euclidean, pixels)
//   block_px   max_t ||b_t - b_t^rec||      (the block's body origin, pixels)
//   block_rad  max_t |wrap(th_t - th_t^rec)| (radians, modulo 2 pi: recorded angles are unwrapped)
// Frame 0 is compared after the setting step; frame t + 1 after command t.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "eval/physics/pusht.h"

namespace pcid::physics {

struct ReplayDeviation {
  std::int64_t frames = 0;
  double pusher_px = 0;
  double block_px = 0;
  double block_rad = 0;
  // The first frame at which block_px or block_rad exceeds `exact` below (-1: none).
  std::int64_t first_inexact_frame = -1;
};

// The tolerances under which a replayed frame counts as exact: the recorded states are float32,
// so a pusher at ~500 px is stored to ~3e-5 px.
struct ReplayTolerance {
  double px = 1e-3;
  double rad = 1e-5;
};

// `states` is frames x 5 ([pusher x, y, block x, y, angle]); `commands` frames x 2 (the goal
// issued at each frame; the last frame's is not executed). Throws std::invalid_argument for other
// shapes or an empty episode.
ReplayDeviation ReplayEpisode(const Eigen::MatrixXd& states, const Eigen::MatrixXd& commands,
                              const PushTOptions& options = {}, const ReplayTolerance& exact = {});

}  // namespace pcid::physics
