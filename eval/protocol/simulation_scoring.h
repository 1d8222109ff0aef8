// d_sim in the protocol: the deviations of every window from PushT's physics (the physics channel,
// eval/monitor/simulation.h), each window's table holding the exact physical state at its first
// frame:
// - d_z = 2 (the pusher alone): each episode's pusher is carried once along its recorded commands
//   from rest at its first frame; a window's table is a fresh one placed at the carried position
//   and velocity of its first frame (the pusher is kinematic: nothing else acts on it).
// - d_z = 5 (pusher and T-block): a window's table starts as physics.initial_state says and is
//   carried along the episode's recorded commands to the window's first frame, so it holds the
//   contact state too. On the real replay this is exact to float32 storage for every nominal
//   window (2.1e-5 px, 2.4e-7 rad) when episodes start from their reset seeds.
// The window's proposal (restored to data units) is then simulated and compared.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "eval/monitor/channels.h"
#include "eval/physics/replay.h"
#include "eval/protocol/options.h"
#include "eval/protocol/prepare.h"
#include "eval/protocol/sampling.h"

namespace pcid::eval {

// Where each episode's table comes from, worked out once per run: with d_z = 2 the pusher carried
// along the episode (position and velocity at every frame), with d_z = 5 the resolved start.
struct EpisodeStart {
  physics::InitialState start = physics::InitialState::kFirstFrame;
  Eigen::MatrixXd pusher;  // d_z = 2: frames x 4, the carried pusher's x, y, v_x, v_y
};
struct SimulationContext {
  const PreparedData* data = nullptr;
  std::vector<EpisodeStart> starts;           // per data->raw episode
  std::map<std::int64_t, std::size_t> index;  // episode id -> position in data->raw
  std::int64_t seeded_episodes = 0;           // d_z = 5 episodes started from their reset seed
};
SimulationContext PrepareSimulation(const PreparedData& data, const PhysicsOptions& options,
                                    int threads);

// Fills scores[i].sim_deviation for every window, in parallel (rows do not depend on `threads`);
// with `drawn`, keeps the simulated states ((K + 1) x 5, data units) of the windows it lists
// (DrawnWindows), in its order, in `simulated`.
void SimulateWindows(const SimulationContext& context, const std::vector<PendingWindow>& windows,
                     int threads, std::vector<WindowScores>& scores,
                     const std::vector<std::size_t>& drawn = {},
                     std::vector<Eigen::MatrixXd>* simulated = nullptr);

// The windows whose simulation a run stores for the report's pictures: the first nominal window,
// and the first perturbed window of each family at its largest rho; for predicted windows (the
// audit), the first of each source.
std::vector<std::size_t> DrawnWindows(const std::vector<PendingWindow>& windows);

// The reason d_sim is off for this shape and options, or "" when it is on.
std::string PhysicsOffReason(const ProposalShape& shape, const PhysicsOptions& options);

}  // namespace pcid::eval
