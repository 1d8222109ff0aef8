#include "eval/physics/replay.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pcid::physics {

ReplayDeviation ReplayEpisode(const Eigen::MatrixXd& states, const Eigen::MatrixXd& commands,
                              const PushTOptions& options, const std::array<double, 3>& tolerance) {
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
    const std::array<double, 3> deviation = {(s.head<2>() - r.head<2>()).norm(),
                                             (s.segment<2>(2) - r.segment<2>(2)).norm(),
                                             std::abs(AngleDifference(s(4), r(4)))};
    for (std::size_t q = 0; q < deviation.size(); ++q) {
      ReplayQuantity& rq = out.quantity[q];
      rq.max = std::max(rq.max, deviation[q]);
      if (rq.first_exceeding < 0 && deviation[q] > tolerance[q]) rq.first_exceeding = t;
    }
  }
  return out;
}

}  // namespace pcid::physics
