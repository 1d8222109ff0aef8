// The embedded default data set: a simulated robot whose every pcid command runs with nothing
// downloaded. By default it is PushT's pusher: a kinematic point in the 512 x 512 workspace driven
// toward its position goal by a PD law (k_p = 100, k_v = 20, 10 Hz control, ten 100 Hz
// semi-implicit Euler substeps per command), velocity zero at each episode start, following
// smooth random goal paths. Each frame records the position before the command and the goal
// issued at that frame, as the real replay buffer does. Deterministic per seed.
//
// `dims` gives the d-dimensional variant (for example a 3-D end effector under the same PD goal
// controller), so tests cover d != 2 with nothing downloaded; the gains may differ per
// coordinate. In every variant the state and the command have the same dimension (the command is
// a position goal of the state).
//
// The law is integrated here, independently of predictors/pd_plant.h (the grey-box model that
// pcid fits to data): the simulator is the world, the plant model is a hypothesis about it.
//
// What it is not: there is no T-block, no contact and no teleoperation noise; the goal paths are
// smooth by construction. Detection figures on simulated data are not PushT figures.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "eval/data/dataset.h"

namespace pcid::eval {

struct SimulatorOptions {
  std::int64_t episodes = 206;    // as many as the real replay buffer
  std::int64_t min_frames = 60;   // episode length drawn uniformly in [min_frames, max_frames]
  std::int64_t max_frames = 190;  // (the real episodes average about 125 frames)
  int dims = 2;                   // d = d_z = d_a
  double kp = 100.0;              // PD gains shared by every coordinate ...
  double kv = 20.0;
  std::vector<double> kp_per_coordinate;  // ... unless given per coordinate (size dims)
  std::vector<double> kv_per_coordinate;
  double control_hz = 10.0;  // commands per second
  int substeps = 10;         // semi-implicit Euler substeps per command
  double workspace = 512.0;  // goals stay in [margin, workspace - margin]^d
  double margin = 16.0;
  double waypoint_sigma = 45.0;  // std of the step between goal-path waypoints
  std::int64_t min_segment = 6;  // frames between waypoints, drawn uniformly in this range
  std::int64_t max_segment = 16;

  // The gains of coordinate c (the per-coordinate value if given, else the shared one).
  double Kp(int c) const {
    return kp_per_coordinate.empty() ? kp : kp_per_coordinate[std::size_t(c)];
  }
  double Kv(int c) const {
    return kv_per_coordinate.empty() ? kv : kv_per_coordinate[std::size_t(c)];
  }
  // True when every option is usable; otherwise false with the reason (key `simulator.<name>`).
  bool IsValid(std::string* error) const;
  bool operator==(const SimulatorOptions&) const = default;
};

// Simulates the episodes for `seed`, untruncated and unfiltered.
std::vector<Episode> SimulateEpisodes(const SimulatorOptions& options, std::uint64_t seed);
// The simulated data set, through FinishDataset (max_frames, the short-episode rule).
Dataset SimulateDataset(const SimulatorOptions& options, std::uint64_t seed,
                        const LoadOptions& load);

}  // namespace pcid::eval
