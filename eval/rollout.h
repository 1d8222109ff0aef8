// 32-step rollouts and their RMSE (paper appendix A, eqs. 20-22), in standardized coordinates:
//
//   RMSE_K = sqrt(1/(K d_z) sum_{k=1..K} ||z~^pred_k - z~^obs_k||^2)                   (eq. 20)
//
//   ensemble  z~^ens_{k+1} = 1/M sum_m [z~^ens_k + f_m(z~^ens_k, a~_k)], the mean fed back (eq. 22)
//   history   z~_{i+1} = z~_i + h(z~_{i-3..i}, a~_{i-4..i-1}, a~_i), predictions fed back into
//             the position history; the four positions and goals before z~_0 come from the
//             recorded episode, so rollout windows start at frame 4 or later
//   direct    z~_{1..32} = z~_0 + g(z~_0, a~_{0..31}), one call
//
// A predictive-error measure; not a workspace distance or a task-success metric.
#pragma once

#include <Eigen/Core>

#include "eval/models.h"
#include "eval/window.h"

namespace pcid::eval {

// A window with the recorded context the history predictor needs.
struct RolloutWindow {
  Window window;
  Eigen::Matrix<double, 3, 2> z_before;  // z~_{-3}, z~_{-2}, z~_{-1}
  Eigen::Matrix<double, 4, 2> a_before;  // a~_{-4} .. a~_{-1}
};

struct RolloutErrors {
  double ensemble = 0.0, history = 0.0, direct = 0.0;
};

class RolloutEvaluator {
 public:
  explicit RolloutEvaluator(const ModelSet& models) : m_(models) {}
  RolloutErrors Evaluate(const RolloutWindow& w);

 private:
  const ModelSet& m_;
  predictors::Mlp::Workspace ws_;
  Eigen::MatrixXd x_, y_;
};

}  // namespace pcid::eval
