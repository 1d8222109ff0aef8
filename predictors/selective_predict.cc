#include "predictors/selective_predict.h"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "predictors/activation.h"
#include "predictors/kernels.h"

namespace pcid::predictors {

namespace {

constexpr int kWidestLanes = 8;  // AVX-512: the batch is padded to a multiple of this

// One past the last nonzero of each row of a column-major rows x cols matrix.
std::vector<int> RowPrefixes(const double* W, int rows, int cols) {
  std::vector<int> prefix(static_cast<std::size_t>(rows), 0);
  for (int k = 0; k < cols; ++k) {
    for (int i = 0; i < rows; ++i) {
      if (W[static_cast<std::ptrdiff_t>(k) * rows + i] != 0.0) {
        prefix[static_cast<std::size_t>(i)] = k + 1;
      }
    }
  }
  return prefix;
}

int MaxPrefix(const std::vector<int>& prefix, const std::vector<int>& rows) {
  int most = 0;
  for (int r : rows) most = std::max(most, prefix[static_cast<std::size_t>(r)]);
  return most;
}

std::vector<int> FirstRows(int n) {
  std::vector<int> rows(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) rows[static_cast<std::size_t>(i)] = i;
  return rows;
}

}  // namespace

SelectivePredictor::SelectivePredictor(const Mlp& mlp, const double* theta,
                                       const std::vector<std::vector<int>>& rows)
    : mlp_(&mlp), theta_(theta), group_of_(rows.size(), -1) {
  const int outputs = mlp.architecture().outputs;
  for (const Mlp::Layer& ly : mlp.layers()) {
    prefixes_.push_back(RowPrefixes(theta + ly.w_offset, ly.out, ly.in));
  }
  if (mlp.skip_offset() >= 0) {
    skip_prefix_ = RowPrefixes(theta + mlp.skip_offset(), outputs, mlp.architecture().inputs);
  }
  std::map<std::vector<int>, int> group_by_rows;
  for (std::size_t c = 0; c < rows.size(); ++c) {
    std::vector<int> r = rows[c];
    std::sort(r.begin(), r.end());
    if (std::adjacent_find(r.begin(), r.end()) != r.end() ||
        (!r.empty() && (r.front() < 0 || r.back() >= outputs))) {
      throw std::invalid_argument("SelectivePredictor: column " + std::to_string(c) +
                                  " selects a repeated or nonexistent output row");
    }
    if (r.empty()) continue;
    auto [it, added] = group_by_rows.emplace(r, static_cast<int>(groups_.size()));
    if (added) groups_.push_back(Plan(r));
    group_of_[c] = it->second;
    groups_[static_cast<std::size_t>(it->second)].columns.push_back(static_cast<int>(c));
  }
  for (Group& g : groups_) {
    const int n = static_cast<int>(g.columns.size());
    g.ld = (n + kWidestLanes - 1) / kWidestLanes * kWidestLanes;
    g.x.setZero(static_cast<Eigen::Index>(g.inputs) * g.ld);  // padding lanes stay zero
    g.h.resize(g.hidden.size());
    for (std::size_t l = 0; l < g.hidden.size(); ++l) {
      g.h[l].setZero(static_cast<Eigen::Index>(g.hidden[l].rows.size()) * g.ld);
    }
    g.y.setZero(static_cast<Eigen::Index>(g.out.rows.size()) * g.ld);
    g.t.setZero(g.y.size());
  }
}

// Works back from the output rows: the last hidden layer's units they read, the units those read,
// down to the inputs.
SelectivePredictor::Group SelectivePredictor::Plan(const std::vector<int>& rows) const {
  const auto& layers = mlp_->layers();
  const std::size_t hidden = layers.size() - 1;
  Group g;
  g.out = Step{theta_ + layers.back().w_offset,
               theta_ + layers.back().b_offset,
               layers.back().out,
               rows,
               {}};
  for (int r : rows) g.out.prefix.push_back(prefixes_.back()[static_cast<std::size_t>(r)]);
  int needed = MaxPrefix(prefixes_.back(), rows);
  g.hidden.resize(hidden);
  for (std::size_t l = hidden; l-- > 0;) {
    const Mlp::Layer& ly = layers[l];
    Step& s = g.hidden[l];
    s = Step{theta_ + ly.w_offset, theta_ + ly.b_offset, ly.out, FirstRows(needed), {}};
    s.prefix.assign(prefixes_[l].begin(), prefixes_[l].begin() + needed);
    needed = MaxPrefix(prefixes_[l], s.rows);
  }
  g.inputs = needed;
  if (mlp_->skip_offset() >= 0) {
    g.skip = Step{theta_ + mlp_->skip_offset(), nullptr, mlp_->architecture().outputs, rows, {}};
    for (int r : rows) g.skip.prefix.push_back(skip_prefix_[static_cast<std::size_t>(r)]);
    g.inputs = std::max(g.inputs, MaxPrefix(skip_prefix_, rows));
  }
  return g;
}

// Mlp::Predict's stages on the gathered batch g.x (inputs x ld, one row of ld lanes per input):
// each hidden layer's sums, plus its bias, through the activation; the output sums plus the
// output bias; plus the linear path's sums.
void SelectivePredictor::Evaluate(Group& g) const {
  static const internal::RowSumsKernel row_sums = internal::BestRowSums();
  const std::ptrdiff_t ld = g.ld;
  const double* in = g.x.data();
  for (std::size_t l = 0; l < g.hidden.size(); ++l) {
    const Step& s = g.hidden[l];
    double* h = g.h[l].data();
    const int units = static_cast<int>(s.rows.size());
    row_sums(s.W, s.stride, s.rows.data(), s.prefix.data(), units, in, ld, h);
    for (int i = 0; i < units; ++i) {
      const double b = s.b[i];
      for (std::ptrdiff_t c = 0; c < ld; ++c) h[i * ld + c] += b;
    }
    const auto n = static_cast<std::size_t>(g.h[l].size());
    if (mlp_->architecture().activation == Activation::kTanh) {
      TanhActivation(h, h, nullptr, n);
    } else {
      SiluActivation(h, h, nullptr, n);
    }
    in = h;
  }
  const int count = static_cast<int>(g.out.rows.size());
  double* y = g.y.data();
  row_sums(g.out.W, g.out.stride, g.out.rows.data(), g.out.prefix.data(), count, in, ld, y);
  for (int i = 0; i < count; ++i) {
    const double b = g.out.b[g.out.rows[static_cast<std::size_t>(i)]];
    for (std::ptrdiff_t c = 0; c < ld; ++c) y[i * ld + c] += b;
  }
  if (g.skip.W == nullptr) return;
  double* t = g.t.data();
  row_sums(g.skip.W, g.skip.stride, g.skip.rows.data(), g.skip.prefix.data(), count, g.x.data(), ld,
           t);
  g.y += g.t;
}

void SelectivePredictor::Predict(const Eigen::Ref<const Eigen::MatrixXd>& x,
                                 Eigen::Ref<Eigen::MatrixXd> y) {
  for (Group& g : groups_) {
    const std::ptrdiff_t ld = g.ld;
    const int n = static_cast<int>(g.columns.size());
    for (int j = 0; j < n; ++j) {
      const auto col = x.col(g.columns[static_cast<std::size_t>(j)]);
      for (int k = 0; k < g.inputs; ++k) g.x[k * ld + j] = col[k];
    }
    Evaluate(g);
    for (std::size_t i = 0; i < g.out.rows.size(); ++i) {
      const int r = g.out.rows[i];
      for (int j = 0; j < n; ++j) {
        y(r, g.columns[static_cast<std::size_t>(j)]) = g.y[static_cast<std::ptrdiff_t>(i) * ld + j];
      }
    }
  }
}

bool SelectivePredictor::GivesPredictBits(const Mlp& mlp, Eigen::Index batch) {
  if (!mlp.PredictsCoefficientwise(batch)) return false;
  const auto& layers = mlp.layers();
  for (std::size_t l = 0; l + 1 < layers.size(); ++l) {
    if ((layers[l].out * batch) % 2 != 0) return false;
  }
  return true;
}

int SelectivePredictor::inputs_read(std::size_t column) const {
  const int g = group_of_.at(column);
  return g < 0 ? 0 : groups_[static_cast<std::size_t>(g)].inputs;
}

long SelectivePredictor::multiply_adds() const {
  long total = 0;
  for (const Group& g : groups_) {
    auto add = [&](const Step& s) {
      for (int p : s.prefix) total += static_cast<long>(p) * g.ld;
    };
    for (const Step& s : g.hidden) add(s);
    add(g.out);
    add(g.skip);
  }
  return total;
}

}  // namespace pcid::predictors
