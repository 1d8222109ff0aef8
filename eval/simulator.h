// The embedded default data set: a simulator of PushT's pusher, so that every pcid command runs
// with nothing downloaded. The pusher is the PD plant of predictors/pd_plant.h (k_p = 100,
// k_v = 20, 10 Hz control, ten 100 Hz semi-implicit Euler substeps), velocity zero at each
// episode start, driven by smooth random goal paths inside the 512 x 512 workspace. Each frame
// records the position before the command and the command (goal) issued at that frame, as the
// real replay buffer does. Deterministic per seed.
//
// What it is not: there is no T-block, no contact and no mouse-teleoperation noise; the goal
// paths are smooth by construction. Detection figures on simulated data are not PushT figures.
#pragma once

#include <cstdint>

#include "eval/dataset.h"
#include "predictors/pd_plant.h"

namespace pcid::eval {

struct SimulatorOptions {
  std::int64_t episodes = 206;    // as many as the real replay buffer
  std::int64_t min_frames = 60;   // episode length drawn uniformly in [min_frames, max_frames]
  std::int64_t max_frames = 190;  // (the real episodes average about 125 frames)
  double kp = 100.0;
  double kv = 20.0;
  predictors::PdPlantOptions plant;  // 10 Hz control, 10 substeps
  double workspace = 512.0;          // goals stay in [margin, workspace - margin]^2
  double margin = 16.0;
  double waypoint_sigma = 45.0;  // std of the step between goal-path waypoints (pixels)
  std::int64_t min_segment = 6;  // frames between waypoints, drawn uniformly in this range
  std::int64_t max_segment = 16;
};

// Simulates the data set for `seed`. The returned Dataset is not yet truncated or filtered; pass
// it through FinishDataset for max_frames and the short-episode rule.
std::vector<Episode> SimulateEpisodes(const SimulatorOptions& options, std::uint64_t seed);
Dataset SimulateDataset(const SimulatorOptions& options, std::uint64_t seed,
                        const LoadOptions& load);

}  // namespace pcid::eval
