// Every score channel of a proposal window, r_state to the trigger (paper section 3, eqs. 6-18),
// plus the plant channel, the engineering-constraint channel and the direct/composed consistency
// channel: every row of the paper's Table 1.
// What each channel supports and what it does not establish (the paper's Table 1) is in the
// channel catalogue (channel_catalogue.h), next to its definition; in short:
//
//   rz1..3, ra1..2, r_state, r_cmd, r_pair: empirical.h ("empirical difference scale").
//
//   d_rms      max_i sqrt(1/d_z sum_j (z~_{i+1,j} - mu_{i,j})^2)                        (eq. 13)
//   r_spread   max_i e^sr_i / c_sr,  e^sr_i = sqrt(1/d_z sum_j ((z~_{i+1,j} - mu_{i,j}) /
//              (sigma_{i,j} + lambda))^2)                                      (eqs. 11, 12, 14)
//   u          max_i sqrt(1/d_z sum_j sigma_{i,j}^2)                                      (eq. 15)
//     with mu, sigma the mean and M-1 sample std of the M members' next-state predictions
//     z~_i + f_m(z~_i, a~_i) (eqs. 8-10). Supports: the proposed next state disagrees with the
//     fitted predictor (d_rms, r_spread), or the members disagree with one another (u). Does not
//     establish: error with respect to the plant (the PushT predictor omits block pose, contact
//     and pusher velocity); u is ensemble spread, not calibrated uncertainty; c_sr only
//     nondimensionalizes r_spread and is not a plant bound or a window-level threshold.
//
//   d_plant    max_{1<=i<K} sqrt(1/d_p sum_j (z~_{i+1,j} - z^_{i+1,j})^2), z^ the identified PD
//              law's two-sample prediction (predictors/plant_fit.h) from (z~_{i-1}, a~_{i-1},
//              z~_i, a~_i), goals mapped into the states' standardized frame, over the d_p
//              coordinates the goals drive (PlantDims: all of them, or PushT's pusher in the full
//              state with the T-block). Transition 0 has no
//              residual: its unknown initial velocity is eliminated, not guessed. Only where
//              commands are position goals of the states. Supports: the proposed states violate
//              the identified law (a physical transition check, kept apart from the empirical
//              channels). Does not establish: anything about the T-block, contact or task
//              success; that the law holds off its data; safety.
//
//   c_limit    the largest violation of the declared limits in data units, each normalised by
//              its limit's scale, 0 when none (limits.h). Supports: a specified state or command
//              violates that constraint under the chosen model and state estimate. Does not
//              establish: complete safety, correct state estimation, or inevitable task failure.
//
//   d_consist  max_{(h,k)} max_s Delta_{h,k,s} / eps_{h,k}, Delta the direct/composed residual
//              of the variable-horizon predictor along the proposal (eq. 1; consistency.h).
//              Supports: direct and composed calls of the same variable-horizon predictor
//              disagree. Does not establish: violation of a physical law or an unsafe task outcome.
//
//   d_sim      max_g dev_g / tol_g over the coordinate groups g (pusher; with d_z = 5 also block
//              position and block angle), dev_g the largest distance between the proposed states
//              and the states PushT's physics reaches under the proposed commands from the
//              physical state at the first frame (simulation.h). Supports: the proposed states do
//              not follow from the proposed commands under the simulator's physics. Does not
//              establish: that the real system's physics equals the simulator's, or task failure.
//
//   d_max      max{r_state, r_cmd, r_spread}                                              (eq. 16)
//   trigger    1 if the selected score exceeds tau = d_(k) over the calibration windows, k = 1 +
//              ceil(0.95 (B - 1)) (eqs. 17-18); a calibration-sample operating point, not a
//              conformal guarantee.
//
// Scoring runs in two steps, because r_spread, d_consist, d_max and the trigger depend on
// calibration that is itself computed from scores: ChannelScorer::ScoreBase computes every channel
// that needs no calibration (and max_i e^sr_i, max_s Delta_{h,k,s} per split);
// SetSpreadReference, SetConsistencyReference and SetTrigger then derive the rest.
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "eval/monitor/channel_catalogue.h"
#include "eval/monitor/consistency.h"
#include "eval/monitor/empirical.h"
#include "eval/monitor/models.h"
#include "eval/monitor/window.h"
#include "predictors/selective_predict.h"

namespace pcid::eval {

struct WindowScores {
  std::array<double, kNumChannels> value{};
  double max_e_sr = 0.0;  // max_i e^sr_i before division by c_sr
  // max_s Delta_{h,k,s} per split before division by eps_{h,k} (consistency.h)
  std::array<double, kMaxConsistencySplits> max_delta{};
  // d_sim's deviations dev_g before division by tol_g (simulation.h): pusher px, block px, block
  // rad; NaN for groups the layout lacks, or when the window was not simulated.
  std::array<double, 3> sim_deviation = {std::numeric_limits<double>::quiet_NaN(),
                                         std::numeric_limits<double>::quiet_NaN(),
                                         std::numeric_limits<double>::quiet_NaN()};

  double operator[](ChannelId id) const { return value[Index(id)]; }
  double& operator[](ChannelId id) { return value[Index(id)]; }
};

// r_spread = max_e_sr / c_sr (eq. 14), d_max = max{r_state, r_cmd, r_spread} (eq. 16), and the
// legacy fixed-threshold trigger_s1 = 1 if d_max > 1 (the archived script's S = 1).
void SetSpreadReference(double c_sr, WindowScores& scores);
// d_consist = max_q max_delta[q] / tolerance[q] (consistency.h).
void SetConsistencyReference(const std::vector<double>& tolerance, WindowScores& scores);
// d_sim_g = sim_deviation[g] / tolerance[g] for the layout's groups, d_sim = their maximum.
void SetSimulationReference(const std::array<double, 3>& tolerance, WindowScores& scores);
// trigger = 1 if scores[channel] > tau else 0 (eq. 18).
void SetTrigger(ChannelId channel, double tau, WindowScores& scores);

// The channels a model set scores, in catalogue order: every channel, but d_plant only when the
// plant is on, d_consist only with a variable-horizon predictor, and d_sim only with the physics
// on (its block and angle parts only for d_z = 5); never the closed loop's own channels
// (IsClosedLoopChannel), which need an episode.
std::vector<ChannelId> ActiveChannels(const ModelSet& models);
// The channels scored online without the physical state: ActiveChannels but d_sim and its parts
// (Monitor::Score with a pusher velocity or a table adds them).
std::vector<ChannelId> ChannelsWithoutPhysics(const ModelSet& models);

// Scores standardized windows with one model set, which it shares (copies of a scorer share the
// immutable models and own their scratch). Use one scorer per thread. Allocation-free after
// construction for windows of the model set's shape.
class ChannelScorer {
 public:
  explicit ChannelScorer(std::shared_ptr<const ModelSet> models);

  // Every channel needing no calibration; r_spread, d_consist, d_max and trigger are NaN.
  WindowScores ScoreBase(const Window& w);
  // Every channel, with the model set's c_sr, consistency tolerances and tau.
  WindowScores Score(const Window& w);
  // e^sr_i, i = 0..K-1, of the last scored window (eq. 11).
  const Eigen::Array<double, 1, Eigen::Dynamic>& e_sr() const { return e_sr_; }
  // Delta_{h,k,s} of the last scored window, split q (consistency.h); only with a
  // variable-horizon predictor.
  const Eigen::ArrayXd& delta(std::size_t q) const { return consistency_->values(q); }
  const ModelSet& models() const { return *m_; }

 private:
  void PredictMember(std::size_t k);
  void ScoreEnsemble(const Window& w, WindowScores& out);
  double PlantResidual(const Window& w) const;
  double LimitViolation(const Window& w);

  std::shared_ptr<const ModelSet> m_;
  ChannelId trigger_channel_;
  // The plant's period map per coordinate (predictors/plant_fit.h), and goals in the states'
  // standardized frame: a = a~ .* goal_scale + goal_offset.
  Eigen::Array<double, 1, Eigen::Dynamic> a11_, a12_, a21_, a22_, b1_, b2_, goal_scale_,
      goal_offset_;
  // Member inputs K x (d_z + d_a) and outputs K x d_z, one transition per row; x_, y_ their
  // transposes for full Predict calls.
  Eigen::MatrixXd xt_, yt_, x_, y_;
  Eigen::MatrixXd mean_, var_, resid_;
  Eigen::MatrixXd var_columns_;     // sigma^2 as d_z x K, for u
  Eigen::ArrayXd sum_sq_, sum_sr_;  // per transition, summed over coordinates
  std::vector<Eigen::MatrixXd> preds_;
  // The members' outputs computed batch-wide (predictors/selective_predict.h), with Predict's
  // bits; empty where those could not be promised (then each member is a full Predict call).
  std::vector<predictors::SelectivePredictor> members_;
  Eigen::Array<double, 1, Eigen::Dynamic> e_sr_;
  predictors::Mlp::Workspace ws_;
  Eigen::MatrixXd z_raw_, a_raw_;  // the window in data units, for c_limit
  std::optional<ConsistencyEvaluator> consistency_;
};

}  // namespace pcid::eval
