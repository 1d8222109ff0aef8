#include "eval/monitor/rollout.h"

#include <cmath>
#include <stdexcept>

namespace pcid::eval {

std::string_view PredictorName(Predictor p) {
  switch (p) {
    case Predictor::kEnsemble:
      return "ensemble";
    case Predictor::kHistory:
      return "history";
    case Predictor::kDirect:
      return "direct";
    case Predictor::kVariableHorizon:
      return "variable_horizon";
  }
  return "?";
}

std::vector<Predictor> RolloutPredictors(const ModelSet& models) {
  std::vector<Predictor> out;
  for (Predictor p : kRolloutPredictors) {
    if (p != Predictor::kVariableHorizon || models.consistency.enabled) out.push_back(p);
  }
  return out;
}

double& RolloutErrors::operator[](Predictor p) {
  switch (p) {
    case Predictor::kEnsemble:
      return ensemble;
    case Predictor::kHistory:
      return history;
    case Predictor::kDirect:
      return direct;
    case Predictor::kVariableHorizon:
      break;
  }
  return variable_horizon;
}

void HistoryInput(const Eigen::Ref<const Eigen::MatrixXd>& z,
                  const Eigen::Ref<const Eigen::MatrixXd>& a, Eigen::Index zi, Eigen::Index ai,
                  int H, Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index dz = z.cols(), da = a.cols();
  for (int h = 0; h < H; ++h) {
    out.segment(h * dz, dz) = z.row(zi - H + 1 + h).transpose();
    out.segment(H * dz + h * da, da) = a.row(ai - H + h).transpose();
  }
  out.segment(H * dz + H * da, da) = a.row(ai).transpose();
}

void DirectInput(const Eigen::Ref<const Eigen::MatrixXd>& z,
                 const Eigen::Ref<const Eigen::MatrixXd>& a, Eigen::Index s, int K,
                 Eigen::Ref<Eigen::VectorXd> out) {
  const Eigen::Index dz = z.cols(), da = a.cols();
  out.head(dz) = z.row(s).transpose();
  for (int i = 0; i < K; ++i) out.segment(dz + da * i, da) = a.row(s + i).transpose();
}

RolloutEvaluator::RolloutEvaluator(std::shared_ptr<const ModelSet> models)
    : m_(std::move(models)), predictors_(RolloutPredictors(*m_)) {
  const ProposalShape& s = m_->shape;
  pred_.resize(s.states(), s.state_dim);
  z_all_.resize(s.states() + s.history - 1, s.state_dim);
  a_all_.resize(s.horizon + s.history, s.command_dim);
}

double RolloutEvaluator::Rmse(const Eigen::MatrixXd& pred, const Window& w) {
  const Eigen::Index K = w.horizon();
  return std::sqrt((pred.bottomRows(K) - w.z.bottomRows(K)).squaredNorm() /
                   (static_cast<double>(w.z.cols()) * static_cast<double>(K)));
}

void RolloutEvaluator::PredictEnsemble(const Window& w) {
  const int dz = m_->shape.state_dim, da = m_->shape.command_dim;
  pred_.row(0) = w.z.row(0);
  x_.resize(dz + da, 1);
  y_.resize(dz, 1);
  mean_.resize(dz);
  for (int k = 0; k < w.horizon(); ++k) {
    x_.col(0).head(dz) = pred_.row(k).transpose();
    x_.col(0).tail(da) = w.a.row(k).transpose();
    mean_.setZero();
    for (const NetModel& n : m_->ensemble) {
      n.mlp.Predict(n.theta.data(), x_, y_, ws_);
      mean_ += y_.col(0).transpose();
    }
    pred_.row(k + 1) = pred_.row(k) + mean_ / static_cast<double>(m_->ensemble.size());
  }
}

// Positions z~_{-H+1..K} (z~_i at row i + H - 1) and goals a~_{-H..K-1} (a~_i at row i + H), the
// predictions fed back into the position history.
void RolloutEvaluator::PredictHistory(const RolloutWindow& rw) {
  const Window& w = rw.window;
  const int H = m_->shape.history, K = w.horizon();
  z_all_.topRows(H - 1) = rw.z_before;
  z_all_.row(H - 1) = w.z.row(0);
  a_all_.topRows(H) = rw.a_before;
  a_all_.bottomRows(K) = w.a;
  x_.resize(m_->shape.history_inputs(), 1);
  y_.resize(m_->shape.state_dim, 1);
  for (int i = 0; i < K; ++i) {
    HistoryInput(z_all_, a_all_, i + H - 1, i + H, H, x_.col(0));
    m_->history.mlp.Predict(m_->history.theta.data(), x_, y_, ws_);
    z_all_.row(i + H) = z_all_.row(i + H - 1) + y_.col(0).transpose();
  }
  pred_ = z_all_.bottomRows(K + 1);
}

void RolloutEvaluator::PredictDirect(const Window& w) {
  const int dz = m_->shape.state_dim, K = w.horizon();
  x_.resize(m_->shape.direct_inputs(), 1);
  y_.resize(m_->shape.direct_outputs(), 1);
  DirectInput(w.z, w.a, 0, K, x_.col(0));
  m_->direct.mlp.Predict(m_->direct.theta.data(), x_, y_, ws_);
  pred_.row(0) = w.z.row(0);
  for (int k = 0; k < K; ++k) {
    pred_.row(k + 1) = w.z.row(0) + y_.col(0).segment(dz * k, dz).transpose();
  }
}

// phi_l(z~_0, a~_{0:l-1}) = z~_0 + block l - 1 of the horizon-causal network, l = 1..K.
void RolloutEvaluator::PredictVariableHorizon(const Window& w) {
  const int dz = m_->shape.state_dim, K = w.horizon();
  const NetModel& net = m_->consistency.net;
  x_.resize(m_->shape.direct_inputs(), 1);
  y_.resize(m_->shape.direct_outputs(), 1);
  DirectInput(w.z, w.a, 0, K, x_.col(0));
  net.mlp.Predict(net.theta.data(), x_, y_, ws_);
  pred_.row(0) = w.z.row(0);
  for (int k = 0; k < K; ++k) {
    pred_.row(k + 1) = w.z.row(0) + y_.col(0).segment(dz * k, dz).transpose();
  }
}

const Eigen::MatrixXd& RolloutEvaluator::Predict(const RolloutWindow& w, Predictor p) {
  switch (p) {
    case Predictor::kEnsemble:
      PredictEnsemble(w.window);
      break;
    case Predictor::kHistory:
      PredictHistory(w);
      break;
    case Predictor::kDirect:
      PredictDirect(w.window);
      break;
    case Predictor::kVariableHorizon:
      if (!m_->consistency.enabled) {
        throw std::invalid_argument("RolloutEvaluator: no variable-horizon predictor");
      }
      PredictVariableHorizon(w.window);
      break;
  }
  return pred_;
}

RolloutErrors RolloutEvaluator::Evaluate(const RolloutWindow& w) {
  RolloutErrors out;
  for (Predictor p : predictors_) out[p] = Rmse(Predict(w, p), w.window);
  return out;
}

}  // namespace pcid::eval
