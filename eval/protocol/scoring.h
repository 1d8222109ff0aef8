// The score stage's computations, in memory: every channel of every sampled window, the
// calibration that the derived channels need (c_sr, the direct/composed tolerances and tau,
// paper eqs. 12, 1 and 17), the rollouts, and the predicted-dynamics audit's proposals.
//
//   c_sr      = spread_margin Q^lin_spread_quantile(V_sr) + eps, V_sr every e^sr_i of the B_sr
//               spread-calibration windows (eq. 12)
//   eps_{h,k} = consistency.margin Q^lin_consistency.quantile(V_{h,k}) + eps, V_{h,k} every
//               direct/composed Delta_{h,k,s} of the same spread-calibration windows (eq. 1;
//               consistency.h)
//   tol_g     = max(d_(k) of d_sim's dev_g over the B calibration windows, the exact-replay
//               tolerance of group g) (eval/monitor/simulation.h)
//   tau_d     = d_(k) over the B calibration windows, k = 1 + ceil(level (B - 1)) (eq. 17), for
//               every channel d; the trigger uses the selected score's
//
// The audit: every rollout of every fitted predictor (rollout.h), paired with the window's recorded
// commands, is a proposal of its own (role 'predicted', source = the predictor), scored with every
// channel once calibration is fixed: can the predictors' predicted dynamics exist under the
// identified plant law (d_plant), and how do the empirical channels see them?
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
  // d_sim's tol_g = max(d_(k) of dev_g over the calibration windows, kSimToleranceFloor[g]), for
  // the layout's groups (NaN for the others, and without the physics).
  std::array<double, 3> sim_tolerance = {std::numeric_limits<double>::quiet_NaN(),
                                         std::numeric_limits<double>::quiet_NaN(),
                                         std::numeric_limits<double>::quiet_NaN()};
  std::vector<double> consistency;  // eps_{h,k}, one per split (empty without d_consist)
  std::map<ChannelId, double> tau;  // every active channel but the trigger
  std::int64_t k = 0, B = 0;
};

// What the spread-calibration windows contribute to calibration, in window order.
struct CalibrationValues {
  std::vector<double> e_sr;  // K per window (eq. 11)
  // Per split: the K - h - k + 1 direct/composed Delta_{h,k,s} of each window (eq. 1).
  std::vector<std::vector<double>> delta;
};

// ScoreBase of every window, in parallel, and the spread-calibration windows' values.
std::vector<WindowScores> ScoreWindows(const std::shared_ptr<const ModelSet>& models,
                                       const std::vector<PendingWindow>& windows, int threads,
                                       const ProgressFn& progress, CalibrationValues& values);

// c_sr and the consistency tolerances from the calibration values, d_sim's tolerances and tau
// from the calibration windows' scores (sim_deviation filled by SimulateWindows); applies them to
// every window's derived channels (r_spread, d_consist, d_sim, d_max, trigger).
Calibration Calibrate(const RunOptions& options, const ModelSet& models,
                      const std::vector<PendingWindow>& windows, const CalibrationValues& values,
                      std::vector<WindowScores>& scores);

// Every channel of every window with a calibrated model set (ChannelScorer::Score), in parallel.
std::vector<WindowScores> ScoreCalibrated(const std::shared_ptr<const ModelSet>& models,
                                          const std::vector<PendingWindow>& windows, int threads);

struct RolloutResults {
  std::vector<RolloutErrors> errors;  // per rollout window
  // The audit's proposals, predictor by predictor (rollout.h order), window by window: the
  // predicted states (z~_0 the recorded one) with the recorded commands.
  std::vector<PendingWindow> predicted;
};

// RMSE_K of every rollout predictor on every rollout window, and the predictions as proposals,
// in parallel.
RolloutResults EvaluateRollouts(const std::shared_ptr<const ModelSet>& models,
                                const std::vector<RolloutWindow>& windows, int threads);

}  // namespace pcid::eval
