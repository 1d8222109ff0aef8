// The score stage's computations, in memory: every channel of every sampled window, the
// calibration that the derived channels need (c_sr and tau, paper eqs. 12 and 17), and the
// rollouts.
//
//   c_sr  = spread_margin Q^lin_spread_quantile(V_sr) + eps, V_sr every e^sr_i of the B_sr
//           spread-calibration windows (eq. 12)
//   tau_d = d_(k) over the B calibration windows, k = 1 + ceil(level (B - 1)) (eq. 17), for every
//           channel d; the trigger uses the selected score's
#pragma once

#include <map>
#include <vector>

#include "eval/monitor/channels.h"
#include "eval/monitor/rollout.h"
#include "eval/protocol/options.h"
#include "eval/protocol/run.h"
#include "eval/protocol/sampling.h"

namespace pcid::eval {

struct Calibration {
  double c_sr = 0.0;
  std::map<ChannelId, double> tau;  // every active channel but the trigger
  std::int64_t k = 0, B = 0;
};

// ScoreBase of every window, in parallel; e^sr of the spread-calibration windows into e_sr (K per
// window, in window order).
std::vector<WindowScores> ScoreWindows(const std::shared_ptr<const ModelSet>& models,
                                       const std::vector<PendingWindow>& windows, int threads,
                                       const ProgressFn& progress, std::vector<double>& e_sr);

// c_sr from the e^sr values and tau from the calibration windows' scores; applies both to every
// window's derived channels (r_spread, d_max, trigger).
Calibration Calibrate(const RunOptions& options, const ModelSet& models,
                      const std::vector<PendingWindow>& windows, const std::vector<double>& e_sr,
                      std::vector<WindowScores>& scores);

// RMSE_K of every rollout predictor on every rollout window, in parallel.
std::vector<RolloutErrors> EvaluateRollouts(const std::shared_ptr<const ModelSet>& models,
                                            const std::vector<RolloutWindow>& windows, int threads);

}  // namespace pcid::eval
