#include "eval/physics/replay.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pcid::physics {

std::string_view InitialStateName(InitialState s) {
  switch (s) {
    case InitialState::kFirstFrame:
      return "first_frame";
    case InitialState::kResetSeed:
      return "reset_seed";
    case InitialState::kAuto:
      return "auto";
  }
  return "?";
}

std::optional<InitialState> ParseInitialState(std::string_view name) {
  for (InitialState s :
       {InitialState::kFirstFrame, InitialState::kResetSeed, InitialState::kAuto}) {
    if (InitialStateName(s) == name) return s;
  }
  return std::nullopt;
}

namespace {

bool WithinExact(const PushTState& a, const PushTState& b) {
  return (a.head<2>() - b.head<2>()).norm() <= kExactReplayTolerance[0] &&
         (a.segment<2>(2) - b.segment<2>(2)).norm() <= kExactReplayTolerance[1] &&
         std::abs(AngleDifference(a(4), b(4))) <= kExactReplayTolerance[2];
}

}  // namespace

InitialState StartEpisode(PushTEnv& env, std::int64_t episode, const PushTState& first_frame,
                          InitialState mode) {
  const bool seed_ok = episode >= 0 && episode <= 0xffffffffLL;
  if (mode == InitialState::kResetSeed && !seed_ok) {
    throw std::invalid_argument("episode id " + std::to_string(episode) +
                                " is not a reset seed (0 .. 2^32 - 1)");
  }
  if (mode != InitialState::kFirstFrame && seed_ok) {
    env.ResetLegacy(ResetState(static_cast<std::uint32_t>(episode)));
    if (mode == InitialState::kResetSeed || WithinExact(env.State(), first_frame)) {
      return InitialState::kResetSeed;
    }
  }
  env.Reset(first_frame);
  return InitialState::kFirstFrame;
}

ReplayDeviation ReplayEpisode(const Eigen::MatrixXd& states, const Eigen::MatrixXd& commands,
                              const ReplayOptions& options) {
  if (states.cols() != kStateDim || commands.cols() != kCommandDim ||
      states.rows() != commands.rows() || states.rows() == 0) {
    throw std::invalid_argument(
        "ReplayEpisode: states must be frames x 5 and commands frames x 2 "
        "with the same frames > 0, got " +
        std::to_string(states.rows()) + " x " + std::to_string(states.cols()) + " and " +
        std::to_string(commands.rows()) + " x " + std::to_string(commands.cols()));
  }
  PushTEnv env(options.physics);
  ReplayDeviation out;
  out.start = StartEpisode(env, options.episode, states.row(0).transpose(), options.start);
  out.frames = states.rows();
  for (Eigen::Index t = 0; t < states.rows(); ++t) {
    if (t > 0) env.Step(commands.row(t - 1).transpose());
    const PushTState s = env.State();
    const PushTState r = states.row(t).transpose();
    const std::array<double, 3> deviation = {(s.head<2>() - r.head<2>()).norm(),
                                             (s.segment<2>(2) - r.segment<2>(2)).norm(),
                                             std::abs(AngleDifference(s(4), r(4)))};
    for (std::size_t q = 0; q < deviation.size(); ++q) {
      ReplayQuantity& rq = out.quantity[q];
      rq.max = std::max(rq.max, deviation[q]);
      if (rq.first_exceeding < 0 && deviation[q] > options.tolerance[q]) rq.first_exceeding = t;
    }
  }
  return out;
}

}  // namespace pcid::physics
