// PushT's rigid-body physics: the pusher disk, the T-block and the walls of the 512 x 512 table, on
// Chipmunk2D (Debian's libchipmunk 7.0.3), set up as diffusion_policy's PushT environment
// (`env/pusht/pusht_env.py`) and gym-pusht set it up. That environment recorded the real replay,
// so a state set here and driven by the recorded commands reproduces the recorded frames (see
// ReplayEpisode in eval/physics/replay.h).
//
// The reference setup, reproduced with its quirks:
// - Space: gravity 0, damping 0, Chipmunk's default solver (10 iterations, collision slop 0.1).
//   With damping 0 a dynamic body's velocity is set to zero at every substep, so the block moves
//   only while something pushes it: it has no momentum of its own.
// - Walls: four segments of radius 2 on the static body, (5,506)-(5,5), (5,5)-(506,5),
//   (506,5)-(506,506), (5,506)-(506,506).
// - Pusher: a kinematic body carrying a circle of radius 15, driven by the PD law below.
// - T-block: a dynamic body of mass 1 with two boxes at scale 30: the bar (-60,30), (60,30),
//   (60,0), (-60,0) and the stem (-15,30), (-15,120), (15,120), (15,30), in body coordinates.
//   Quirk: its moment is twice the bar's cpMomentForPoly (the reference computes both inertias
//   from the bar's vertices). Its centre of gravity is the plain mean of the two boxes'
//   centroids, (0, 45), not the area-weighted one. Its shapes keep Chipmunk's default friction 0
//   and elasticity 0: the reference sets `friction` on the bodies, where it has no effect.
// - Bodies and shapes are added in the reference's order (walls, pusher, bar, stem), which fixes
//   Chipmunk's shape ids and hence the order in which contacts are solved.
// - Control: one command is a position goal g held for 10 substeps of 0.01 s (10 Hz); before
//   each substep the pusher's velocity becomes v + (k_p (g - p) + k_v (0 - v)) 0.01 with
//   k_p = 100, k_v = 20, then the space steps.
// - Setting a state: the pusher's position, then the block's angle, then the block's position,
//   then one 0.01 s step. Chipmunk turns a body about its centre of gravity, so the order of angle
//   and position matters; this is the reference's non-legacy order, the one the replay needs.
// - Angles are not wrapped: State() returns the block's angle as Chipmunk accumulates it, as
//   the replay buffer records it. The gym-shaped observation wraps it to [0, 2 pi).
// - Goal: the pose (256, 256, pi/4). Coverage is the area of the T inside the goal T over the
//   goal T's area; success is coverage > 0.95 and the reward is clip(coverage / 0.95, 0, 1).
// - Reset: the reference draws the state from numpy's legacy RandomState(seed): pusher x, y from
//   randint(50, 450), block x, y from randint(100, 400), angle randn() 2 pi - pi. ResetState()
//   reproduces those draws bit for bit (MT19937, numpy's masked integer rejection and its polar
//   Gaussian).
//
// This is a plain library: no database, no configuration files, nothing else of pcid.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "eval/physics/coverage.h"

namespace pcid::physics {

// [pusher x, pusher y, block x, block y, block angle]: pixels and radians, the replay buffer's
// `data/state` columns. The block's position is its body origin (the middle of the bar's top
// edge), not its centre of gravity.
using PushTState = Eigen::Matrix<double, 5, 1>;
inline constexpr int kStateDim = 5;
inline constexpr int kCommandDim = 2;

// The physical parameters. The defaults are the reference's; the others are the shifts of the
// closed-loop protocol (Sentinel's T-block scale, a heavier block, a weaker pusher gain).
struct PushTOptions {
  double block_scale = 1.0;  // multiplies the T's size (the reference's scale 30)
  // Sentinel's separate x and y scales of the T (its pusht_env.py): the bar's length and the
  // stem's end scale by block_scale_x, the bar's and the stem's thickness by block_scale_y (the
  // reference's scale 30 * block_scale * block_scale_y, length 4 * block_scale_x /
  // block_scale_y). Both 1: the T of block_scale alone.
  double block_scale_x = 1.0;
  double block_scale_y = 1.0;
  // Multiply the block's mass and its moment. Against the kinematic (infinitely heavy) pusher,
  // with the block's velocity reset every substep, only their ratio shapes the motion: scaling
  // both by one factor leaves the block's path unchanged, scaling the moment alone turns it
  // more or less readily.
  double mass_scale = 1.0;
  double moment_scale = 1.0;
  double k_p = 100.0;  // PD gains of the pusher's velocity law
  double k_v = 20.0;
  int substeps = 10;  // physics steps per command
  double substep_seconds = 0.01;

  // True when every option is usable; otherwise false with the reason in *error.
  bool IsValid(std::string* error) const;
  bool operator==(const PushTOptions&) const = default;
};

// One PushT table. Not copyable (a Chipmunk space has no copy); movable.
class PushTEnv {
 public:
  static constexpr double kGoalX = 256.0;
  static constexpr double kGoalY = 256.0;
  static constexpr double kGoalAngle = 0.785398163397448309616;  // pi / 4
  static constexpr double kSuccessCoverage = 0.95;
  static constexpr double kWorkspace = 512.0;
  static constexpr double kPusherRadius = 15.0;

  // A table in the reference's initial layout (pusher at (256, 400), block at (256, 300), angle
  // 0); throws std::invalid_argument for options that are not IsValid.
  explicit PushTEnv(const PushTOptions& options = {});
  ~PushTEnv();
  PushTEnv(PushTEnv&&) noexcept;
  PushTEnv& operator=(PushTEnv&&) noexcept;
  PushTEnv(const PushTEnv&) = delete;
  PushTEnv& operator=(const PushTEnv&) = delete;

  // Rebuilds the table, draws the reference's random state for `seed` and sets it.
  PushTState Reset(std::uint32_t seed);
  // Rebuilds the table and sets `state` (see "Setting a state" above). The pusher's velocity is
  // zero before the setting step.
  void Reset(const PushTState& state);
  // Sets `state` on the current table, keeping velocities and cached contacts (the reference's
  // set_state, which `Reset` calls on a fresh table).
  void SetState(const PushTState& state);
  // Moves the pusher and the block to `state` (the block's angle, then its position, as SetState)
  // without stepping: velocities and Chipmunk's cached contact impulses stay. For putting a
  // replayed table on a recorded pose, keeping the physical state a pose does not carry.
  void PlacePose(const PushTState& state);
  // Rebuilds the table and sets `state` as the reference's legacy set_state (legacy=True) does:
  // the block's position before its angle, so that the angle turns the block about its centre of
  // gravity after it was placed; then one 0.01 s step. For reconstructing states that were set
  // this way (see InitialState in replay.h).
  void ResetLegacy(const PushTState& state);
  // One control step toward the position goal (10 substeps of the PD law).
  void Step(const Eigen::Vector2d& goal);
  // Changes the PD gains from the next step on (the closed-loop gain fault); throws
  // std::invalid_argument for gains that are not finite and > 0.
  void SetGains(double k_p, double k_v);

  PushTState State() const;
  Eigen::Vector2d PusherVelocity() const;
  // Sets the pusher's velocity (for a state taken from elsewhere: the PD law needs it).
  void SetPusherVelocity(const Eigen::Vector2d& velocity);
  // True when some substep of the last Step (or of the setting step) left a contact involving the
  // block: with the pusher or a wall. Without one the block cannot have moved.
  bool BlockTouched() const { return block_touched_; }

  // Area of the T inside the goal T over the goal T's area, in [0, 1] (Boost.Geometry).
  double Coverage() const;
  bool Success() const { return Coverage() > kSuccessCoverage; }
  // clip(coverage / 0.95, 0, 1).
  double Reward() const;

  // The T's two boxes (bar, stem) as world-frame polygons (4 vertices each, counter-clockwise),
  // at the block's pose or at the goal pose: for drawing and for coverage.
  std::vector<Quad> BlockPolygons() const;
  std::vector<Quad> GoalPolygons() const;

  const PushTOptions& options() const { return options_; }

 private:
  struct Table;
  void Substep(const Eigen::Vector2d& goal);

  PushTOptions options_;
  std::unique_ptr<Table> table_;
  bool block_touched_ = false;
};

// The state the reference's reset draws for `seed` (numpy's RandomState(seed)), before it is set.
PushTState ResetState(std::uint32_t seed);

// a - b taken modulo 2 pi into [-pi, pi]: the difference of two unwrapped angles.
double AngleDifference(double a, double b);

}  // namespace pcid::physics
