#include "eval/rollout.h"

#include <cmath>

#include "eval/training.h"

namespace pcid::eval {

RolloutErrors RolloutEvaluator::Evaluate(const RolloutWindow& rw) {
  const Window& w = rw.window;
  RolloutErrors out;
  auto rmse = [&](const States& pred) {
    return std::sqrt((pred.bottomRows(kHorizon) - w.z.bottomRows(kHorizon)).squaredNorm() /
                     (2.0 * kHorizon));
  };
  States pred;

  // Ensemble mean fed back.
  pred.row(0) = w.z.row(0);
  x_.resize(4, 1);
  y_.resize(2, 1);
  for (int k = 0; k < kHorizon; ++k) {
    x_.col(0) << pred.row(k).transpose(), w.a.row(k).transpose();
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const NetModel& n : m_.ensemble) {
      n.mlp.Forward(n.theta.data(), x_, y_, ws_);
      mean += y_.col(0);
    }
    pred.row(k + 1) = pred.row(k) + (mean / double(m_.ensemble.size())).transpose();
  }
  out.ensemble = rmse(pred);

  // History predictor, recursive. Positions z~_{-3..32}, goals a~_{-4..31} indexed with offsets.
  Eigen::Matrix<double, kHorizon + 4, 2> z_all;  // rows: z~_{-3} .. z~_32
  Eigen::Matrix<double, kHorizon + 4, 2> a_all;  // rows: a~_{-4} .. a~_31
  z_all.topRows(3) = rw.z_before;
  z_all.row(3) = w.z.row(0);
  a_all.topRows(4) = rw.a_before;
  a_all.bottomRows(kHorizon) = w.a;
  x_.resize(kHistoryInputs, 1);
  for (int i = 0; i < kHorizon; ++i) {
    // z~_i is row i + 3; a~_i is row i + 4.
    for (int h = 0; h < kHistory; ++h) {
      x_.col(0).segment<2>(2 * h) = z_all.row(i + h).transpose();
      x_.col(0).segment<2>(2 * kHistory + 2 * h) = a_all.row(i + h).transpose();
    }
    x_.col(0).segment<2>(4 * kHistory) = a_all.row(i + 4).transpose();
    m_.history.mlp.Forward(m_.history.theta.data(), x_, y_, ws_);
    z_all.row(i + 4) = z_all.row(i + 3) + y_.col(0).transpose();
  }
  pred = z_all.bottomRows(kHorizon + 1);
  out.history = rmse(pred);

  // Direct predictor, one call.
  x_.resize(kDirectInputs, 1);
  y_.resize(kDirectOutputs, 1);
  x_.col(0).head<2>() = w.z.row(0).transpose();
  for (int i = 0; i < kHorizon; ++i) x_.col(0).segment<2>(2 + 2 * i) = w.a.row(i).transpose();
  m_.direct.mlp.Forward(m_.direct.theta.data(), x_, y_, ws_);
  pred.row(0) = w.z.row(0);
  for (int k = 0; k < kHorizon; ++k) {
    pred.row(k + 1) = w.z.row(0) + y_.col(0).segment<2>(2 * k).transpose();
  }
  out.direct = rmse(pred);
  y_.resize(2, 1);
  return out;
}

}  // namespace pcid::eval
