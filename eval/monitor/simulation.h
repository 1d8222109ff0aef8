// d_sim, the physics channel: how far a proposal's states lie from what its commands do under
// PushT's rigid-body physics (eval/physics, Chipmunk2D). The proposal's commands are executed on a
// table holding the physical state at the proposal's first frame; for each coordinate group g,
//   dev_pusher = max_{0<=i<=K} ||p_i - p^sim_i||               (pixels)
//   dev_block  = max_i ||b_i - b^sim_i||                       (pixels; d_z = 5 only)
//   dev_angle  = max_i |wrap(theta_i - theta^sim_i)|           (radians modulo 2 pi; d_z = 5 only)
// with s^sim_0 the table's state and s^sim_{i+1} the state after command a_i, and
//   d_sim_g = dev_g / tol_g,   d_sim = max_g d_sim_g
// (channels.h, SetSimulationReference), tol_g calibrated on nominal calibration windows.
//
// Layouts: d_z = 2 is the pusher alone (x, y): the pusher is kinematic, so its path depends only on
// its position, its velocity and the commands, and the block is kept off the table. d_z = 5 is
// PushT's full state (pusher x, y, block x, y, angle): the block moves only through contact, so
// the table must hold the contact state too.
//
// What the table must hold at the first frame, which a proposal does not carry:
// - the pusher's velocity, always (the PD law integrates it);
// - with the block, the contact state: Chipmunk's cached contact impulses. A table carried from
//   the episode's start along its recorded commands has them exactly (the protocol does this for
//   recorded windows). A fresh table set to a bare pose and velocity (TableAt) does not: measured
//   on the real replay, its 32-step block errors are exact at the median but reach 0.6 px at the
//   90th percentile and 1.3 px + 100 rad at the 99th.
//
// Supports: the proposed states do not follow from the proposed commands under the simulator's
// physics. Does not establish: that the real system's physics equals the simulator's, or task
// failure.
#pragma once

#include <Eigen/Core>
#include <array>

#include "eval/physics/pusht.h"

namespace pcid::eval {

// Raw deviations [pusher px, block px, block rad]; NaN for groups the layout lacks.
using SimDeviation = std::array<double, 3>;

// The exact-replay tolerances (eval/physics/replay.h): floors of the calibrated tolerances, so
// that a data set whose nominal windows replay exactly still gets tolerances above float32
// storage precision.
inline constexpr std::array<double, 3> kSimToleranceFloor = {1e-3, 1e-3, 1e-5};

// True for the layouts d_sim knows: d_a = 2 and d_z = 2 or 5.
bool IsPushTLayout(int state_dim, int command_dim);

// The table's pose for a proposal state row (data units): d_z = 5 as it is; d_z = 2 with the
// block kept off the table (at (-1000, -1000), beyond the walls and the pusher's reach).
physics::PushTState TablePose(const Eigen::Ref<const Eigen::RowVectorXd>& state);

// A fresh table placed at `state` (a proposal row, data units) with the pusher moving at
// `pusher_velocity` (px/s), without a setting step. Exact for d_z = 2; approximate with the block
// (no contact history, see above).
physics::PushTEnv TableAt(const Eigen::Ref<const Eigen::RowVectorXd>& state,
                          const Eigen::Vector2d& pusher_velocity,
                          const physics::PushTOptions& options = {});

// Executes the proposal's commands (K x 2, data units) on `env` from its current state and
// returns the deviations of the proposal's states ((K + 1) x d_z, data units) from the simulated
// ones. `env` ends K steps later. With `simulated`, also the simulated states ((K + 1) x 5).
SimDeviation SimulateAndCompare(physics::PushTEnv& env, const Eigen::MatrixXd& states,
                                const Eigen::MatrixXd& commands,
                                Eigen::MatrixXd* simulated = nullptr);

}  // namespace pcid::eval
