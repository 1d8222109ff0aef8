#include "eval/channels.h"

#include <cmath>
#include <limits>

namespace pcid::eval {

double WindowScores::Channel(std::string_view name) const {
  double out = std::numeric_limits<double>::quiet_NaN();
  ForEachChannel([&](std::string_view n, double v) {
    if (n == name) out = v;
  });
  return out;
}

ChannelScorer::ChannelScorer(const ModelSet& models)
    : m_(models),
      plant_(predictors::ComputePeriodMap<double>(models.plant_kp, models.plant_kv,
                                                  models.plant_options)) {
  const Standardizer& s = models.standardizer;
  // a in z-standardized units: (a - m_z) / (s_z + eps) with a = a~ (s_a + eps) + m_a.
  goal_scale_ = (s.a_std.array() + s.epsilon) / (s.z_std.array() + s.epsilon);
  goal_offset_ = (s.a_mean - s.z_mean).array() / (s.z_std.array() + s.epsilon);
  x_.resize(4, kHorizon);
  y_.resize(2, kHorizon);
  sum_.resize(2, kHorizon);
  sum_sq_.resize(2, kHorizon);
  preds_.assign(models.ensemble.size(), Eigen::MatrixXd(2, kHorizon));
}

WindowScores ChannelScorer::Score(const Window& w) {
  WindowScores out;
  out.empirical = ComputeEmpiricalScores(w, m_.scales);

  // Ensemble: z~^(m)_{i+1} = z~_i + f_m(z~_i, a~_i), i = 0..K-1 (eq. 8).
  x_.topRows(2) = w.z.topRows(kHorizon).transpose();
  x_.bottomRows(2) = w.a.transpose();
  const auto next = w.z.bottomRows(kHorizon).transpose();  // z~_{1..K}, 2 x K
  const double M = static_cast<double>(m_.ensemble.size());
  sum_.setZero();
  for (std::size_t k = 0; k < m_.ensemble.size(); ++k) {
    m_.ensemble[k].mlp.Forward(m_.ensemble[k].theta.data(), x_, y_, ws_);
    preds_[k] = x_.topRows(2) + y_;
    sum_ += preds_[k];
  }
  const Eigen::MatrixXd& mu = sum_ /= M;  // eq. 9
  sum_sq_.setZero();
  for (const Eigen::MatrixXd& p : preds_) sum_sq_.array() += (p - mu).array().square();
  sum_sq_ /= (M - 1.0);  // sigma^2, eq. 10
  const auto sigma = sum_sq_.array().sqrt();
  const auto resid = (next - mu).array();
  out.d_rms = std::sqrt(resid.square().colwise().mean().maxCoeff());  // eq. 14
  e_sr_ = (resid / (sigma + m_.lambda)).square().colwise().mean().sqrt();
  out.max_e_sr = e_sr_.maxCoeff();
  out.r_spread = out.max_e_sr / m_.c_sr;                   // eq. 15
  out.u = std::sqrt(sum_sq_.colwise().mean().maxCoeff());  // eq. 16

  // Plant: two-sample prediction of z~_{i+1}, i = 1..K-1, in the positions' frame.
  double plant_max = 0.0;
  for (int i = 1; i < kHorizon; ++i) {
    const Eigen::Array2d a_prev =
        w.a.row(i - 1).array() * goal_scale_.array() + goal_offset_.array();
    const Eigen::Array2d a_now = w.a.row(i).array() * goal_scale_.array() + goal_offset_.array();
    const Eigen::Array2d pred = predictors::PredictNextPosition<double, Eigen::Array2d>(
        plant_, w.z.row(i - 1).transpose().array(), a_prev, w.z.row(i).transpose().array(), a_now);
    plant_max = std::max(plant_max, (w.z.row(i + 1).transpose().array() - pred).square().mean());
  }
  out.d_plant = std::sqrt(plant_max);

  out.d_max = std::max({out.empirical.r_state, out.empirical.r_cmd, out.r_spread});
  out.trigger = out.Channel(m_.trigger_score) > m_.tau ? 1.0 : 0.0;
  return out;
}

}  // namespace pcid::eval
