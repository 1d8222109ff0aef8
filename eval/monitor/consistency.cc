#include "eval/monitor/consistency.h"

#include <algorithm>
#include <map>
#include <stdexcept>

namespace pcid::eval {

ConsistencyEvaluator::ConsistencyEvaluator(const ModelSet& m)
    : net_(&m.consistency.net), splits_(m.consistency.splits) {
  if (!m.consistency.enabled || splits_.empty()) {
    throw std::invalid_argument("ConsistencyEvaluator: no variable-horizon predictor");
  }
  dz_ = m.shape.state_dim;
  da_ = m.shape.command_dim;
  K_ = m.shape.horizon;
  int shortest = K_;
  for (const ConsistencySplit& s : splits_) shortest = std::min(shortest, s.h + s.k);
  starts_ = K_ - shortest + 1;
  std::map<std::pair<int, int>, int> column;  // (s, h) -> inner column
  inner_of_.resize(splits_.size());
  delta_.resize(splits_.size());
  for (std::size_t q = 0; q < splits_.size(); ++q) {
    const ConsistencySplit& sp = splits_[q];
    for (int s = 0; s + sp.h + sp.k <= K_; ++s) {
      auto [it, added] = column.emplace(std::make_pair(s, sp.h), static_cast<int>(inner_.size()));
      if (added) inner_.emplace_back(s, sp.h);
      inner_of_[q].push_back(it->second);
    }
    delta_[q].resize(static_cast<Eigen::Index>(inner_of_[q].size()));
  }
  const int inputs = m.shape.direct_inputs(), outputs = m.shape.direct_outputs();
  // Commands past the proposal's end stay zero: the causal network never reads them.
  x_outer_.setZero(inputs, starts_);
  y_outer_.setZero(outputs, starts_);
  x_inner_.setZero(inputs, static_cast<Eigen::Index>(inner_.size()));
  y_inner_.setZero(outputs, static_cast<Eigen::Index>(inner_.size()));
  SelectOutputs();
}

// The output rows of block b: dz b .. dz b + dz - 1.
void ConsistencyEvaluator::SelectOutputs() {
  const predictors::Mlp& mlp = net_->mlp;
  const auto columns = static_cast<Eigen::Index>(inner_.size());
  outer_commands_.resize(static_cast<std::size_t>(starts_));
  inner_commands_.resize(inner_.size());
  for (int s = 0; s < starts_; ++s) outer_commands_[static_cast<std::size_t>(s)] = K_ - s;
  for (std::size_t c = 0; c < inner_.size(); ++c) {
    inner_commands_[c] = K_ - inner_[c].first - inner_[c].second;
  }
  if (!predictors::SelectivePredictor::GivesPredictBits(mlp, starts_) ||
      !predictors::SelectivePredictor::GivesPredictBits(mlp, columns)) {
    return;  // full calls
  }
  std::vector<std::vector<int>> outer_rows(static_cast<std::size_t>(starts_)),
      inner_rows(inner_.size());
  auto add_block = [&](std::vector<int>& rows, int block) {
    for (int j = 0; j < dz_; ++j) {
      const int r = dz_ * block + j;
      if (std::find(rows.begin(), rows.end(), r) == rows.end()) rows.push_back(r);
    }
  };
  for (std::size_t q = 0; q < splits_.size(); ++q) {
    const int h = splits_[q].h, k = splits_[q].k;
    for (std::size_t s = 0; s < inner_of_[q].size(); ++s) {
      add_block(outer_rows[s], h - 1);
      add_block(outer_rows[s], h + k - 1);
      add_block(inner_rows[static_cast<std::size_t>(inner_of_[q][s])], k - 1);
    }
  }
  outer_selected_.emplace(mlp, net_->theta.data(), outer_rows);
  inner_selected_.emplace(mlp, net_->theta.data(), inner_rows);
  // Only the inputs the selected outputs read are filled in.
  auto commands = [&](const predictors::SelectivePredictor& p, std::size_t c) {
    return std::max(0, (p.inputs_read(c) - dz_ + da_ - 1) / da_);
  };
  for (std::size_t s = 0; s < outer_commands_.size(); ++s) {
    outer_commands_[s] = std::min(outer_commands_[s], commands(*outer_selected_, s));
  }
  for (std::size_t c = 0; c < inner_commands_.size(); ++c) {
    inner_commands_[c] = std::min(inner_commands_[c], commands(*inner_selected_, c));
  }
}

void ConsistencyEvaluator::Evaluate(const Window& w, double* raw_max) {
  // Direct calls from every start: column s holds (z~_s, a~_s, .., a~_{K-1}, 0, ..).
  for (int s = 0; s < starts_; ++s) {
    x_outer_.col(s).head(dz_) = w.z.row(s).transpose();
    const int end = s + outer_commands_[static_cast<std::size_t>(s)];
    for (int i = s; i < end; ++i) {
      x_outer_.col(s).segment(dz_ + da_ * (i - s), da_) = w.a.row(i).transpose();
    }
  }
  Predict(outer_selected_, x_outer_, y_outer_);
  // Composed calls: from phi_h(z~_s, a~_{s:s+h-1}) on with a~_{s+h}, ...
  for (std::size_t c = 0; c < inner_.size(); ++c) {
    const auto [s, h] = inner_[c];
    const auto col = static_cast<Eigen::Index>(c);
    x_inner_.col(col).head(dz_) =
        w.z.row(s).transpose() + y_outer_.col(s).segment(dz_ * (h - 1), dz_);
    const int end = s + h + inner_commands_[c];
    for (int i = s + h; i < end; ++i) {
      x_inner_.col(col).segment(dz_ + da_ * (i - s - h), da_) = w.a.row(i).transpose();
    }
  }
  Predict(inner_selected_, x_inner_, y_inner_);
  for (std::size_t q = 0; q < splits_.size(); ++q) {
    const int h = splits_[q].h, k = splits_[q].k;
    Eigen::ArrayXd& d = delta_[q];
    for (Eigen::Index s = 0; s < d.size(); ++s) {
      const Eigen::Index c = inner_of_[q][static_cast<std::size_t>(s)];
      const auto direct = w.z.row(s).transpose() + y_outer_.col(s).segment(dz_ * (h + k - 1), dz_);
      const auto composed = x_inner_.col(c).head(dz_) + y_inner_.col(c).segment(dz_ * (k - 1), dz_);
      d[s] = (direct - composed).norm();
    }
    raw_max[q] = d.maxCoeff();
  }
}

void ConsistencyEvaluator::Predict(std::optional<predictors::SelectivePredictor>& selected,
                                   const Eigen::MatrixXd& x, Eigen::MatrixXd& y) {
  if (selected) {
    selected->Predict(x, y);
  } else {
    net_->mlp.Predict(net_->theta.data(), x, y, ws_);
  }
}

double ConsistencyScore(const double* raw_max, const std::vector<double>& tolerance) {
  double worst = 0.0;
  for (std::size_t q = 0; q < tolerance.size(); ++q) {
    worst = std::max(worst, raw_max[q] / tolerance[q]);
  }
  return worst;
}

}  // namespace pcid::eval
