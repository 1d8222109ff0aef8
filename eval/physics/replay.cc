#include "eval/physics/replay.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pcid::physics {

ReplayDeviation ReplayEpisode(const Eigen::MatrixXd& states, const Eigen::MatrixXd& commands,
                              const PushTOptions& options, const ReplayTolerance& exact) {
  if (states.cols() != kStateDim || commands.cols() != kCommandDim ||
      states.rows() != commands.rows() || states.rows() == 0) {
    throw std::invalid_argument(
        "ReplayEpisode: states must be frames x 5 and commands frames x 2 "
        "with the same frames > 0, got " +
        std::to_string(states.rows()) + " x " + std::to_string(states.cols()) + " and " +
        std::to_string(commands.rows()) + " x " + std::to_string(commands.cols()));
  }
  PushTEnv env(options);
  env.Reset(PushTState(states.row(0).transpose()));
  ReplayDeviation out;
  out.frames = states.rows();
  for (Eigen::Index t = 0; t < states.rows(); ++t) {
    if (t > 0) env.Step(commands.row(t - 1).transpose());
    const PushTState s = env.State();
    const PushTState r = states.row(t).transpose();
    const double block_px = (s.segment<2>(2) - r.segment<2>(2)).norm();
    const double block_rad = std::abs(AngleDifference(s(4), r(4)));
    out.pusher_px = std::max(out.pusher_px, (s.head<2>() - r.head<2>()).norm());
    out.block_px = std::max(out.block_px, block_px);
    out.block_rad = std::max(out.block_rad, block_rad);
    if (out.first_inexact_frame < 0 && (block_px > exact.px || block_rad > exact.rad)) {
      out.first_inexact_frame = t;
    }
  }
  return out;
}

}  // namespace pcid::physics
