#include "eval/monitor/consistency.h"

#include <algorithm>
#include <cmath>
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
  outer_first_.resize(static_cast<std::size_t>(starts_));
  for (int s = 0; s < starts_; ++s) outer_first_[static_cast<std::size_t>(s)] = s;
  for (const auto& [s, h] : inner_) inner_first_.push_back(s + h);
  SelectOutputs();
}

// The output rows of block b: dz b .. dz b + dz - 1.
void ConsistencyEvaluator::SelectOutputs() {
  const predictors::Mlp& mlp = net_->mlp;
  const auto columns = static_cast<Eigen::Index>(inner_.size());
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
}

// Direct calls from every start s: inputs (z~_s, a~_s, .., a~_{K-1}, 0, ..).
void ConsistencyEvaluator::DirectCalls(const Window& w) {
  if (!outer_selected_) {
    for (int s = 0; s < starts_; ++s) {
      x_outer_.col(s).head(dz_) = w.z.row(s).transpose();
      for (int i = s; i < K_; ++i) {
        x_outer_.col(s).segment(dz_ + da_ * (i - s), da_) = w.a.row(i).transpose();
      }
    }
    net_->mlp.Predict(net_->theta.data(), x_outer_, y_outer_, ws_);
    return;
  }
  outer_selected_->PredictFrom(
      [&](int k, const int* columns, int n, double* dst) {
        FillInputs(w, w.z.data(), 1, w.z.rows(), outer_first_.data(), k, columns, n, dst);
      },
      y_outer_);
}

// Composed calls: from phi_h(z~_s, a~_{s:s+h-1}) on with a~_{s+h}, ...; their start states into
// the first d_z rows of x_inner_.
void ConsistencyEvaluator::ComposedCalls(const Window& w) {
  for (std::size_t c = 0; c < inner_.size(); ++c) {
    const auto [s, h] = inner_[c];
    const auto col = static_cast<Eigen::Index>(c);
    x_inner_.col(col).head(dz_) =
        w.z.row(s).transpose() + y_outer_.col(s).segment(dz_ * (h - 1), dz_);
  }
  if (!inner_selected_) {
    for (std::size_t c = 0; c < inner_.size(); ++c) {
      const auto [s, h] = inner_[c];
      for (int i = s + h; i < K_; ++i) {
        x_inner_.col(static_cast<Eigen::Index>(c)).segment(dz_ + da_ * (i - s - h), da_) =
            w.a.row(i).transpose();
      }
    }
    net_->mlp.Predict(net_->theta.data(), x_inner_, y_inner_, ws_);
    return;
  }
  inner_selected_->PredictFrom(
      [&](int k, const int* columns, int n, double* dst) {
        FillInputs(w, x_inner_.data(), x_inner_.rows(), 1, inner_first_.data(), k, columns, n, dst);
      },
      y_inner_);
}

// Input k of the calls `columns`: coordinate k of their start states (column c's at
// states[c column_stride + k coordinate_stride]) for k < d_z, else a coordinate of the command
// first[c] + i, zero past the proposal's end.
void ConsistencyEvaluator::FillInputs(const Window& w, const double* states,
                                      std::ptrdiff_t column_stride,
                                      std::ptrdiff_t coordinate_stride, const int* first, int k,
                                      const int* columns, int n, double* dst) const {
  if (k < dz_) {
    const double* row = states + k * coordinate_stride;
    for (int j = 0; j < n; ++j) dst[j] = row[columns[j] * column_stride];
    return;
  }
  const int i = (k - dz_) / da_;
  const double* a = w.a.data() + static_cast<std::ptrdiff_t>((k - dz_) % da_) * w.a.rows();
  for (int j = 0; j < n; ++j) {
    const int t = first[columns[j]] + i;
    dst[j] = t < K_ ? a[t] : 0.0;
  }
}

void ConsistencyEvaluator::Evaluate(const Window& w, double* raw_max) {
  DirectCalls(w);
  ComposedCalls(w);
  for (std::size_t q = 0; q < splits_.size(); ++q) {
    const int h = splits_[q].h, k = splits_[q].k;
    Eigen::ArrayXd& d = delta_[q];
    double worst = 0.0;
    for (Eigen::Index s = 0; s < d.size(); ++s) {
      const Eigen::Index c = inner_of_[q][static_cast<std::size_t>(s)];
      const double* direct = y_outer_.data() + s * y_outer_.rows() + dz_ * (h + k - 1);
      const double* start = x_inner_.data() + c * x_inner_.rows();
      const double* composed = y_inner_.data() + c * y_inner_.rows() + dz_ * (k - 1);
      // ||(z~_s + direct) - (start + composed)||_2, the squares summed coordinate by coordinate
      double sum = 0.0;
      for (int j = 0; j < dz_; ++j) {
        const double e = (w.z(s, j) + direct[j]) - (start[j] + composed[j]);
        sum += e * e;
      }
      d[s] = std::sqrt(sum);
      worst = std::max(worst, d[s]);
    }
    raw_max[q] = worst;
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
