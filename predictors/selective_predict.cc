#include "predictors/selective_predict.h"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "predictors/activation.h"
#include "predictors/kernels.h"

namespace pcid::predictors {

namespace {

constexpr std::ptrdiff_t kPackRows = 16;  // packed rows are padded to a multiple of this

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

int MaxPrefix(const std::vector<int>& prefix) {
  return prefix.empty() ? 0 : *std::max_element(prefix.begin(), prefix.end());
}

std::vector<int> FirstRows(int n) {
  std::vector<int> rows(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) rows[static_cast<std::size_t>(i)] = i;
  return rows;
}

// An even number of doubles, so that an activation runs over whole pairs.
Eigen::Index Even(Eigen::Index n) { return n + n % 2; }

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
    const auto n = static_cast<int>(g.columns.size());
    g.ld = n == 1 ? 1 : static_cast<int>(Even(n));
    g.x.setZero(static_cast<Eigen::Index>(g.inputs) * g.ld);  // padding lanes stay zero
    g.h.resize(g.hidden.size());
    for (std::size_t l = 0; l < g.hidden.size(); ++l) {
      g.h[l].setZero(Even(static_cast<Eigen::Index>(g.hidden[l].prefix.size()) * g.ld));
    }
    g.y.setZero(static_cast<Eigen::Index>(g.rows.size()) * g.ld);
  }
}

SelectivePredictor::Step SelectivePredictor::Pack(const double* W, int stride, const double* b,
                                                  const std::vector<int>& rows,
                                                  const std::vector<int>& prefix) const {
  Step s;
  s.prefix = prefix;
  const auto count = static_cast<std::ptrdiff_t>(rows.size());
  if (stride % kPackRows == 0 && rows == FirstRows(static_cast<int>(count))) {
    s.np = stride;
    s.in_place = W;
    s.in_place_bias = b;
    return s;
  }
  s.np = std::max<std::ptrdiff_t>(kPackRows, (count + kPackRows - 1) / kPackRows * kPackRows);
  const int longest = MaxPrefix(prefix);
  s.packed.assign(static_cast<std::size_t>(s.np * longest), 0.0);
  for (std::ptrdiff_t i = 0; i < count; ++i) {
    const int r = rows[static_cast<std::size_t>(i)];
    for (int k = 0; k < prefix[static_cast<std::size_t>(i)]; ++k) {
      s.packed[static_cast<std::size_t>(k * s.np + i)] =
          W[static_cast<std::ptrdiff_t>(k) * stride + r];
    }
  }
  if (b != nullptr) {
    s.packed_bias.assign(static_cast<std::size_t>(s.np), 0.0);
    for (std::ptrdiff_t i = 0; i < count; ++i) {
      s.packed_bias[static_cast<std::size_t>(i)] = b[rows[static_cast<std::size_t>(i)]];
    }
  }
  return s;
}

// Works back from the output rows: the last hidden layer's units they read, the units those read,
// down to the inputs.
SelectivePredictor::Group SelectivePredictor::Plan(const std::vector<int>& rows) const {
  const auto& layers = mlp_->layers();
  const std::size_t hidden = layers.size() - 1;
  Group g;
  g.rows = rows;
  auto prefixes_of = [&](const std::vector<int>& all, const std::vector<int>& selected) {
    std::vector<int> p;
    for (int r : selected) p.push_back(all[static_cast<std::size_t>(r)]);
    return p;
  };
  const std::vector<int> out_prefix = prefixes_of(prefixes_.back(), rows);
  g.out = Pack(theta_ + layers.back().w_offset, layers.back().out, theta_ + layers.back().b_offset,
               rows, out_prefix);
  int needed = MaxPrefix(out_prefix);
  g.hidden.resize(hidden);
  for (std::size_t l = hidden; l-- > 0;) {
    const Mlp::Layer& ly = layers[l];
    const std::vector<int> units = FirstRows(needed);
    const std::vector<int> prefix = prefixes_of(prefixes_[l], units);
    g.hidden[l] = Pack(theta_ + ly.w_offset, ly.out, theta_ + ly.b_offset, units, prefix);
    needed = MaxPrefix(prefix);
  }
  g.inputs = needed;
  if (mlp_->skip_offset() >= 0) {
    const std::vector<int> skip_prefix = prefixes_of(skip_prefix_, rows);
    g.skip = Pack(theta_ + mlp_->skip_offset(), mlp_->architecture().outputs, nullptr, rows,
                  skip_prefix);
    g.inputs = std::max(g.inputs, MaxPrefix(skip_prefix));
  }
  return g;
}

// Mlp::Predict's stages on the gathered batch g.x (inputs x ld, one row of ld lanes per input):
// each hidden layer's sums plus its bias, through the activation; the output sums plus the output
// bias, plus the linear path's sums.
void SelectivePredictor::Evaluate(Group& g) const {
  static const internal::RowSumsKernel row_sums = internal::BestRowSums();
  static const internal::RowSumsAcrossKernel row_sums_across = internal::BestRowSumsAcross();
  auto sums = [&](const Step& s, const double* in, bool accumulate, double* out) {
    const auto count = static_cast<int>(s.prefix.size());
    if (g.ld == 1) {
      row_sums_across(s.weights(), s.np, s.prefix.data(), count, in, s.bias(), accumulate, out);
    } else {
      row_sums(s.weights(), s.np, s.prefix.data(), count, in, g.ld, s.bias(), accumulate, out);
    }
  };
  const double* in = g.x.data();
  for (std::size_t l = 0; l < g.hidden.size(); ++l) {
    double* h = g.h[l].data();
    sums(g.hidden[l], in, false, h);
    const auto n = static_cast<std::size_t>(g.h[l].size());
    if (mlp_->architecture().activation == Activation::kTanh) {
      TanhActivation(h, h, nullptr, n);
    } else {
      SiluActivation(h, h, nullptr, n);
    }
    in = h;
  }
  sums(g.out, in, false, g.y.data());
  if (!g.skip.prefix.empty()) sums(g.skip, g.x.data(), true, g.y.data());
}

void SelectivePredictor::Scatter(const Group& g, Eigen::Ref<Eigen::MatrixXd> y) const {
  const auto ld = static_cast<std::ptrdiff_t>(g.ld);
  for (std::size_t j = 0; j < g.columns.size(); ++j) {
    double* col = y.data() + g.columns[j] * y.outerStride();
    const double* src = g.y.data() + static_cast<std::ptrdiff_t>(j);
    for (std::size_t i = 0; i < g.rows.size(); ++i) {
      col[g.rows[i]] = src[static_cast<std::ptrdiff_t>(i) * ld];
    }
  }
}

void SelectivePredictor::Predict(const Eigen::Ref<const Eigen::MatrixXd>& x,
                                 Eigen::Ref<Eigen::MatrixXd> y) {
  PredictFrom(
      [&](int k, const int* columns, int n, double* dst) {
        const double* row = x.data() + k;
        for (int j = 0; j < n; ++j) dst[j] = row[columns[j] * x.outerStride()];
      },
      y);
}

void SelectivePredictor::PredictTransposed(const Eigen::Ref<const Eigen::MatrixXd>& xt,
                                           Eigen::Ref<Eigen::MatrixXd> yt) {
  for (Group& g : groups_) {
    const std::ptrdiff_t ld = g.ld;
    const auto n = static_cast<std::ptrdiff_t>(g.columns.size());
    for (int k = 0; k < g.inputs; ++k) {
      const double* src = xt.data() + k * xt.outerStride();
      double* dst = g.x.data() + k * ld;
      for (std::ptrdiff_t j = 0; j < n; ++j) dst[j] = src[g.columns[static_cast<std::size_t>(j)]];
    }
    Evaluate(g);
    for (std::size_t i = 0; i < g.rows.size(); ++i) {
      double* dst = yt.data() + g.rows[i] * yt.outerStride();
      const double* src = g.y.data() + static_cast<std::ptrdiff_t>(i) * ld;
      for (std::ptrdiff_t j = 0; j < n; ++j) dst[g.columns[static_cast<std::size_t>(j)]] = src[j];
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
    for (const Step* s : {&g.out, &g.skip}) {
      for (int p : s->prefix) total += static_cast<long>(p) * g.ld;
    }
    for (const Step& s : g.hidden) {
      for (int p : s.prefix) total += static_cast<long>(p) * g.ld;
    }
  }
  return total;
}

}  // namespace pcid::predictors
