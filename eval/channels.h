// Every score channel of a proposal window (paper section 3, eqs. 4-16, plus the plant channel).
//
// What each channel supports and what it does not establish (the paper's Table 1):
//
//   rz1..3, ra1..2, r_state, r_cmd, r_pair: see empirical.h ("empirical difference scale").
//
//   d_rms      max_i sqrt(1/d_z sum_j (z~_{i+1,j} - mu_{i,j})^2)                        (eq. 14)
//   r_spread   max_i e^sr_i / c_sr,  e^sr_i = sqrt(1/d_z sum_j ((z~_{i+1,j} - mu_{i,j}) /
//              (sigma_{i,j} + lambda))^2)                                          (eqs. 12, 15)
//   u          max_i sqrt(1/d_z sum_j sigma_{i,j}^2)                                      (eq. 16)
//     with mu, sigma the mean and M-1 sample std of the M members' next-state predictions
//     z~_i + f_m(z~_i, a~_i) (eqs. 9-11).
//     Supports: the proposed next pusher position disagrees with the fitted predictor (d_rms,
//     r_spread), or the members disagree with one another (u).
//     Does not establish: error with respect to the PushT plant (the predictor omits block pose,
//     contact and pusher velocity); u is ensemble spread, not calibrated uncertainty; c_sr only
//     nondimensionalizes r_spread and is not a plant bound or a window-level threshold.
//
//   d_plant    max_{1<=i<K} sqrt(1/d_z sum_j (z~_{i+1,j} - z^_{i+1,j})^2), z^ the grey-box PD
//              plant's two-sample prediction (plant_fit.h) from (z~_{i-1}, a~_{i-1}, z~_i, a~_i),
//              goals mapped into the positions' standardized frame. Transition 0 has no
//              residual: its unknown initial velocity is eliminated, not guessed.
//     Supports: the proposed positions violate the identified pusher law (a physical transition
//     check, kept apart from the empirical channels as the paper's conclusion asks).
//     Does not establish: anything about the T-block, contact or task success; that the fitted
//     law holds outside the data it was identified on; safety.
//
//   d_max      max{r_state, r_cmd, r_spread}                                              (eq. 16)
//     A heterogeneous composite: its parts are not equally discriminative or semantically
//     equivalent because they share a normalization.
//   trigger    1 if the selected score exceeds tau = d_(k) over the calibration windows, k = 1 +
//              ceil(0.95 (B - 1)) (eqs. 17-18); a calibration-sample operating point, not a
//              conformal guarantee.
//
// The diagnostic vector g = (rz1, rz2, rz3, ra1, ra2, d_rms, r_spread, u) is those channels.
#pragma once

#include <Eigen/Core>
#include <string_view>
#include <vector>

#include "eval/empirical.h"
#include "eval/models.h"
#include "eval/window.h"
#include "predictors/plant_fit.h"

namespace pcid::eval {

struct WindowScores {
  EmpiricalScores empirical;
  double d_rms = 0.0;
  double max_e_sr = 0.0;  // max_i e^sr_i before division by c_sr
  double r_spread = 0.0;
  double u = 0.0;
  double d_plant = 0.0;
  double d_max = 0.0;
  double trigger = 0.0;

  // The value of a channel by name; NaN for an unknown name.
  double Channel(std::string_view name) const;

  // Calls f(name, value) for every channel written to the database, in ChannelNames() order.
  template <typename F>
  void ForEachChannel(F&& f) const {
    f("u", u);
    f("d_rms", d_rms);
    f("r_spread", r_spread);
    f("r_state", empirical.r_state);
    f("d_max", d_max);
    f("r_cmd", empirical.r_cmd);
    f("d_plant", d_plant);
    f("trigger", trigger);
    f("rz1", empirical.rz[0]);
    f("rz2", empirical.rz[1]);
    f("rz3", empirical.rz[2]);
    f("ra1", empirical.ra[0]);
    f("ra2", empirical.ra[1]);
    f("r_pair", empirical.r_pair);
  }
};

// Scores standardized windows with one model set. Owns its scratch buffers: use one scorer per
// thread. Allocation-free after construction.
class ChannelScorer {
 public:
  explicit ChannelScorer(const ModelSet& models);
  // All channels; r_spread uses models.c_sr, trigger models.tau on models.trigger_score.
  WindowScores Score(const Window& w);
  // e^sr_i, i = 0..K-1, of the last scored window (eq. 12).
  const Eigen::Array<double, 1, kHorizon>& e_sr() const { return e_sr_; }

 private:
  const ModelSet& m_;
  predictors::PeriodMap<double> plant_;
  Eigen::RowVector2d goal_scale_, goal_offset_;  // a in the z frame = a~ .* scale + offset
  Eigen::MatrixXd x_, y_;                        // member inputs (4 x K) and outputs (2 x K)
  Eigen::MatrixXd sum_, sum_sq_;
  std::vector<Eigen::MatrixXd> preds_;
  Eigen::Array<double, 1, kHorizon> e_sr_;
  predictors::Mlp::Workspace ws_;
};

}  // namespace pcid::eval
