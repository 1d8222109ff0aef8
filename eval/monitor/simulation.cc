#include "eval/monitor/simulation.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace pcid::eval {

bool IsPushTLayout(int state_dim, int command_dim) {
  return command_dim == physics::kCommandDim && (state_dim == 2 || state_dim == physics::kStateDim);
}

physics::PushTState TablePose(const Eigen::Ref<const Eigen::RowVectorXd>& state) {
  if (state.size() == physics::kStateDim) return state.transpose();
  if (state.size() != 2) {
    throw std::invalid_argument("d_sim: a state needs 2 or 5 coordinates, got " +
                                std::to_string(state.size()));
  }
  physics::PushTState pose;
  pose << state(0), state(1), -1000.0, -1000.0, 0.0;
  return pose;
}

physics::PushTEnv TableAt(const Eigen::Ref<const Eigen::RowVectorXd>& state,
                          const Eigen::Vector2d& pusher_velocity,
                          const physics::PushTOptions& options) {
  physics::PushTEnv env(options);
  env.PlacePose(TablePose(state));
  env.SetPusherVelocity(pusher_velocity);
  return env;
}

SimDeviation SimulateAndCompare(physics::PushTEnv& env, const Eigen::MatrixXd& states,
                                const Eigen::MatrixXd& commands, Eigen::MatrixXd* simulated) {
  const Eigen::Index K = commands.rows(), dz = states.cols();
  if (states.rows() != K + 1 || commands.cols() != physics::kCommandDim ||
      !IsPushTLayout(int(dz), int(commands.cols()))) {
    throw std::invalid_argument("d_sim: states must be (K + 1) x 2 or 5 and commands K x 2");
  }
  const bool block = dz == physics::kStateDim;
  const double none = std::numeric_limits<double>::quiet_NaN();
  SimDeviation worst = {0.0, block ? 0.0 : none, block ? 0.0 : none};
  if (simulated) simulated->resize(K + 1, physics::kStateDim);
  for (Eigen::Index i = 0; i <= K; ++i) {
    if (i > 0) env.Step(commands.row(i - 1).transpose());
    const physics::PushTState s = env.State();
    if (simulated) simulated->row(i) = s.transpose();
    worst[0] = std::max(worst[0], (states.row(i).head<2>().transpose() - s.head<2>()).norm());
    if (!block) continue;
    worst[1] =
        std::max(worst[1], (states.row(i).segment<2>(2).transpose() - s.segment<2>(2)).norm());
    worst[2] = std::max(worst[2], std::abs(physics::AngleDifference(states(i, 4), s(4))));
  }
  return worst;
}

}  // namespace pcid::eval
