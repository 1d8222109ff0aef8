#include "eval/monitor/channels.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "predictors/plant_fit.h"

namespace pcid::eval {

void SetSpreadReference(double c_sr, WindowScores& s) {
  s[ChannelId::kRSpread] = s.max_e_sr / c_sr;
  s[ChannelId::kDMax] =
      std::max({s[ChannelId::kRState], s[ChannelId::kRCmd], s[ChannelId::kRSpread]});
  s[ChannelId::kTriggerS1] = s[ChannelId::kDMax] > 1.0 ? 1.0 : 0.0;
}

void SetConsistencyReference(const std::vector<double>& tolerance, WindowScores& s) {
  s[ChannelId::kDConsist] = ConsistencyScore(s.max_delta.data(), tolerance);
}

void SetSimulationReference(const std::array<double, 3>& tolerance, WindowScores& s) {
  constexpr std::array<ChannelId, 3> kParts = {ChannelId::kDSimPusher, ChannelId::kDSimBlock,
                                               ChannelId::kDSimAngle};
  double worst = -std::numeric_limits<double>::infinity();
  for (std::size_t g = 0; g < kParts.size(); ++g) {
    if (std::isnan(s.sim_deviation[g])) continue;
    s[kParts[g]] = s.sim_deviation[g] / tolerance[g];
    worst = std::max(worst, s[kParts[g]]);
  }
  s[ChannelId::kDSim] = std::isinf(worst) ? std::numeric_limits<double>::quiet_NaN() : worst;
}

void SetTrigger(ChannelId channel, double tau, WindowScores& s) {
  s[ChannelId::kTrigger] = s[channel] > tau ? 1.0 : 0.0;
}

std::vector<ChannelId> ActiveChannels(const ModelSet& models) {
  std::vector<ChannelId> out;
  for (const ChannelInfo& c : ChannelCatalogue()) {
    if (IsClosedLoopChannel(c.id)) continue;
    if (c.id == ChannelId::kDPlant && !models.plant.enabled) continue;
    if (c.id == ChannelId::kDConsist && !models.consistency.enabled) continue;
    if (IsSimulationChannel(c.id) && !models.physics.enabled) continue;
    if ((c.id == ChannelId::kDSimBlock || c.id == ChannelId::kDSimAngle) &&
        models.shape.state_dim != 5) {
      continue;
    }
    out.push_back(c.id);
  }
  return out;
}

std::vector<ChannelId> ChannelsWithoutPhysics(const ModelSet& models) {
  std::vector<ChannelId> out = ActiveChannels(models);
  std::erase_if(out, [](ChannelId id) { return IsSimulationChannel(id); });
  return out;
}

ChannelScorer::ChannelScorer(std::shared_ptr<const ModelSet> models) : m_(std::move(models)) {
  std::string error;
  if (!m_ || !m_->IsValid(&error, /*calibrated=*/false)) {
    throw std::invalid_argument("ChannelScorer: invalid model set: " + error);
  }
  const ProposalShape& shape = m_->shape;
  const int dz = shape.state_dim, K = shape.horizon;
  trigger_channel_ = *ChannelByName(m_->trigger_score);
  if (m_->plant.enabled) {
    const int dp = PlantDims(shape);  // the pusher's coordinates in PushT's full state
    for (auto* v : {&a11_, &a12_, &a21_, &a22_, &b1_, &b2_}) v->resize(dp);
    for (int c = 0; c < dp; ++c) {
      const auto pm =
          predictors::ComputePeriodMap<double>(m_->plant.Kp(c), m_->plant.Kv(c), m_->plant.options);
      a11_[c] = pm.a11, a12_[c] = pm.a12, a21_[c] = pm.a21, a22_[c] = pm.a22;
      b1_[c] = pm.b1, b2_[c] = pm.b2;
    }
    // a in z-standardized units: (a - m_z) / (s_z + eps) with a = a~ (s_a + eps) + m_a.
    const Standardizer& s = m_->standardizer;
    goal_scale_ = (s.a_std.array() + s.epsilon) / (s.z_std.head(dp).array() + s.epsilon);
    goal_offset_ = (s.a_mean - s.z_mean.head(dp)).array() / (s.z_std.head(dp).array() + s.epsilon);
  }
  xt_.resize(K, shape.one_step_inputs());
  yt_.resize(K, dz);
  mean_.resize(K, dz);
  var_.resize(K, dz);
  resid_.resize(K, dz);
  var_columns_.resize(dz, K);
  for (Eigen::ArrayXd* a : {&sum_sq_, &sum_sr_}) a->resize(K);
  preds_.assign(m_->ensemble.size(), Eigen::MatrixXd(K, dz));
  bool batched = true;
  for (const NetModel& n : m_->ensemble) {
    batched = batched && predictors::SelectivePredictor::GivesPredictBits(n.mlp, K);
  }
  const std::vector<std::vector<int>> every_output(K, [&] {
    std::vector<int> rows(static_cast<std::size_t>(dz));
    for (int r = 0; r < dz; ++r) rows[static_cast<std::size_t>(r)] = r;
    return rows;
  }());
  for (std::size_t k = 0; batched && k < m_->ensemble.size(); ++k) {
    members_.emplace_back(m_->ensemble[k].mlp, m_->ensemble[k].theta.data(), every_output);
  }
  if (!batched) {
    x_.resize(shape.one_step_inputs(), K);
    y_.resize(dz, K);
  }
  e_sr_.resize(K);
  z_raw_.resize(shape.states(), dz);
  a_raw_.resize(K, shape.command_dim);
  if (m_->consistency.enabled) consistency_.emplace(*m_);
}

// Member k's increments f_k(z~_i, a~_i), i = 0..K-1, into yt_ (K x d_z).
void ChannelScorer::PredictMember(std::size_t k) {
  if (!members_.empty()) {
    members_[k].PredictTransposed(xt_, yt_);
    return;
  }
  x_ = xt_.transpose();
  m_->ensemble[k].mlp.Predict(m_->ensemble[k].theta.data(), x_, y_, ws_);
  yt_ = y_.transpose();
}

// The K transitions run along the rows (K x d_z matrices); d_rms's and e^sr's means over
// coordinates are summed coordinate by coordinate (as the expressions they replace, whose mixed
// storage orders summed in sequence), then divided by d_z.
void ChannelScorer::ScoreEnsemble(const Window& w, WindowScores& out) {
  const int dz = m_->shape.state_dim, K = m_->shape.horizon;
  // Members: z~^(m)_{i+1} = z~_i + f_m(z~_i, a~_i), i = 0..K-1 (eq. 8).
  xt_.leftCols(dz) = w.z.topRows(K);
  xt_.rightCols(m_->shape.command_dim) = w.a;
  const auto next = w.z.bottomRows(K);  // z~_{1..K}, K x d_z
  const double M = static_cast<double>(m_->ensemble.size());
  mean_.setZero();
  for (std::size_t k = 0; k < m_->ensemble.size(); ++k) {
    PredictMember(k);
    preds_[k] = xt_.leftCols(dz) + yt_;
    mean_ += preds_[k];
  }
  mean_ /= M;  // mu, eq. 9
  var_.setZero();
  for (const Eigen::MatrixXd& p : preds_) var_.array() += (p - mean_).array().square();
  var_ /= (M - 1.0);  // sigma^2, eq. 10
  // Per transition i, the sums over coordinates, coordinate by coordinate from the first.
  resid_ = next - mean_;
  auto row_sums = [&](const auto& term, Eigen::ArrayXd& sum) {
    sum = term(0);
    for (int c = 1; c < dz; ++c) sum += term(c);
  };
  row_sums([&](int c) { return resid_.col(c).array().square(); }, sum_sq_);
  row_sums(
      [&](int c) {
        return (resid_.col(c).array() / (var_.col(c).array().sqrt() + m_->lambda)).square();
      },
      sum_sr_);
  out[ChannelId::kDRms] = std::sqrt((sum_sq_ / dz).maxCoeff());  // eq. 13
  e_sr_ = (sum_sr_ / dz).sqrt().transpose();                     // eq. 11
  out.max_e_sr = e_sr_.maxCoeff();
  // u sums contiguous coordinates, which Eigen's reduction adds in its packet order (not in
  // sequence once d_z > 2): the sigma^2 columns of a d_z x K matrix keep that order's bits.
  var_columns_ = var_.transpose();
  out[ChannelId::kU] = std::sqrt(var_columns_.colwise().mean().maxCoeff());  // eq. 15
}

// Two-sample prediction of z~_{i+1}, i = 1..K-1, in the states' frame (plant_fit.h), as one
// expression per transition (no temporaries):
//   v_{i-1} = (z_i - a11 z_{i-1} - b1 a_{i-1}) / a12,   v_i = a21 z_{i-1} + a22 v_{i-1} + b2
//   a_{i-1}, z^_{i+1} = a11 z_i + a12 v_i + b1 a_i.
double ChannelScorer::PlantResidual(const Window& w) const {
  double worst = 0.0;
  const Eigen::Index dp = a11_.size();  // PlantDims: the coordinates the law governs
  for (int i = 1; i < w.horizon(); ++i) {
    const auto a_prev = w.a.row(i - 1).array() * goal_scale_ + goal_offset_;
    const auto a_now = w.a.row(i).array() * goal_scale_ + goal_offset_;
    const auto x_prev = w.z.row(i - 1).head(dp).array();
    const auto x = w.z.row(i).head(dp).array();
    const auto v_prev = (x - a11_ * x_prev - b1_ * a_prev) / a12_;
    const auto v = a21_ * x_prev + a22_ * v_prev + b2_ * a_prev;
    const auto pred = a11_ * x + a12_ * v + b1_ * a_now;
    worst = std::max(worst, (w.z.row(i + 1).head(dp).array() - pred).square().mean());
  }
  return std::sqrt(worst);
}

// The window back in data units (the Standardizer's inverse), then limits.h.
double ChannelScorer::LimitViolation(const Window& w) {
  const Standardizer& s = m_->standardizer;
  z_raw_ = ((w.z.array().rowwise() * (s.z_std.array() + s.epsilon)).rowwise() + s.z_mean.array())
               .matrix();
  a_raw_ = ((w.a.array().rowwise() * (s.a_std.array() + s.epsilon)).rowwise() + s.a_mean.array())
               .matrix();
  return LimitScore(m_->limits, z_raw_, a_raw_);
}

WindowScores ChannelScorer::ScoreBase(const Window& w) {
  WindowScores out;
  out.value.fill(std::numeric_limits<double>::quiet_NaN());
  const EmpiricalScores e = ComputeEmpiricalScores(w, m_->scales);
  out[ChannelId::kRz1] = e.rz[0];
  out[ChannelId::kRz2] = e.rz[1];
  out[ChannelId::kRz3] = e.rz[2];
  out[ChannelId::kRa1] = e.ra[0];
  out[ChannelId::kRa2] = e.ra[1];
  out[ChannelId::kRState] = e.r_state;
  out[ChannelId::kRCmd] = e.r_cmd;
  out[ChannelId::kRPair] = e.r_pair;
  ScoreEnsemble(w, out);
  if (m_->plant.enabled) out[ChannelId::kDPlant] = PlantResidual(w);
  out[ChannelId::kCLimit] = LimitViolation(w);
  if (consistency_) consistency_->Evaluate(w, out.max_delta.data());
  return out;
}

WindowScores ChannelScorer::Score(const Window& w) {
  WindowScores out = ScoreBase(w);
  SetSpreadReference(m_->c_sr, out);
  if (consistency_) SetConsistencyReference(m_->consistency.tolerance, out);
  SetTrigger(trigger_channel_, m_->tau, out);
  return out;
}

}  // namespace pcid::eval
