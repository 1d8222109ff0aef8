#include "predictors/mlp.h"

#include <cmath>
#include <stdexcept>

#include "predictors/activation.h"

namespace pcid::predictors {

using Eigen::Map;
using Eigen::MatrixXd;

namespace {

// Eigen sizes GEMM's blocks from the processor's cache sizes, read at run time, and the blocking
// fixes the order in which a product's terms are summed: one fit on two processors with different
// caches would differ in its last bits, and so would every row after it. pcid plans every product
// with the same sizes wherever it runs -- a 32 KiB L1, a 256 KiB L2 and an 8 MiB L3 -- so that the
// same config and seed give the same rows on every machine. This runs when the library loads,
// before any product.
[[maybe_unused]] const bool kBlockingPinned = [] {
  Eigen::setCpuCacheSizes(32 * 1024, 256 * 1024, 8 * 1024 * 1024);
  return true;
}();

constexpr Eigen::Index kSmallBatch = 64;
constexpr Eigen::Index kSmallWeights = 128 * 128;

// A small batch (online scoring: one window) through a small weight matrix skips GEMM packing via
// a coefficient-wise product; large layers (the paper's 256- and 384-wide networks) keep GEMM's
// blocking even for one window. Forward and Predict make the same choice, so their bits agree.
bool UseLazyProduct(Eigen::Index batch, Eigen::Index rows, Eigen::Index cols) {
  return batch <= kSmallBatch && rows * cols <= kSmallWeights;
}
}  // namespace

std::optional<Activation> ParseActivation(std::string_view name) {
  if (name == "tanh") return Activation::kTanh;
  if (name == "silu") return Activation::kSilu;
  return std::nullopt;
}

std::string_view ActivationName(Activation a) { return a == Activation::kTanh ? "tanh" : "silu"; }

Mlp::Mlp(MlpArchitecture architecture) : arch_(std::move(architecture)) {
  if (arch_.inputs <= 0 || arch_.outputs <= 0)
    throw std::invalid_argument("Mlp: empty input/output");
  int in = arch_.inputs, offset = 0;
  std::vector<int> widths = arch_.hidden;
  widths.push_back(arch_.outputs);
  for (int w : widths) {
    if (w <= 0) throw std::invalid_argument("Mlp: layer widths must be positive");
    Layer L{in, w, offset, offset + in * w};
    offset += in * w + w;
    layers_.push_back(L);
    in = w;
  }
  if (arch_.linear_skip) {
    skip_offset_ = offset;
    offset += arch_.outputs * arch_.inputs;
  }
  num_parameters_ = offset;
}

void Mlp::Prepare(Workspace& ws, Eigen::Index n) const {
  const std::size_t L = layers_.size();
  if (ws.post.size() != L) {
    ws.post.assign(L, MatrixXd());
    ws.slope.assign(L, MatrixXd());
  }
  ws.post[0].resize(arch_.inputs, n);
  for (std::size_t l = 1; l < L; ++l) {
    ws.post[l].resize(layers_[l - 1].out, n);
    ws.slope[l].resize(layers_[l - 1].out, n);
  }
}

// tanh(a) = 1 - 2 / (exp(2a) + 1) and silu(a) = a / (1 + exp(-a)) with their slopes
// (activation.h); both saturate cleanly (no NaN) for large |a|.
void Mlp::Activate(const MatrixXd& pre, MatrixXd& post, MatrixXd& slope) const {
  const auto n = static_cast<std::size_t>(pre.size());
  if (arch_.activation == Activation::kTanh) {
    TanhActivation(pre.data(), post.data(), slope.data(), n);
  } else {
    SiluActivation(pre.data(), post.data(), slope.data(), n);
  }
}

void Mlp::ActivateOnly(const MatrixXd& pre, MatrixXd& post) const {
  const auto n = static_cast<std::size_t>(pre.size());
  if (arch_.activation == Activation::kTanh) {
    TanhActivation(pre.data(), post.data(), nullptr, n);
  } else {
    SiluActivation(pre.data(), post.data(), nullptr, n);
  }
}

void Mlp::OutputLayer(const double* theta, const Eigen::Ref<const MatrixXd>& x,
                      const Eigen::Ref<const MatrixXd>& last, Eigen::Ref<MatrixXd> y) const {
  const Eigen::Index n = x.cols();
  const Layer& out = layers_.back();
  Map<const MatrixXd> W(theta + out.w_offset, out.out, out.in);
  Map<const Eigen::VectorXd> b(theta + out.b_offset, out.out);
  if (UseLazyProduct(n, out.out, out.in)) {
    y.noalias() = W.lazyProduct(last);
  } else {
    y.noalias() = W * last;
  }
  y.colwise() += b;
  if (skip_offset_ >= 0) {
    Map<const MatrixXd> S(theta + skip_offset_, arch_.outputs, arch_.inputs);
    if (UseLazyProduct(n, arch_.outputs, arch_.inputs)) {
      y.noalias() += S.lazyProduct(x);
    } else {
      y.noalias() += S * x;
    }
  }
}

bool Mlp::PredictsCoefficientwise(Eigen::Index batch) const {
  for (const Layer& ly : layers_) {
    if (!UseLazyProduct(batch, ly.out, ly.in)) return false;
  }
  return skip_offset_ < 0 || UseLazyProduct(batch, arch_.outputs, arch_.inputs);
}

void Mlp::Predict(const double* theta, const Eigen::Ref<const MatrixXd>& x, Eigen::Ref<MatrixXd> y,
                  Workspace& ws) const {
  const Eigen::Index n = x.cols();
  const std::size_t L = layers_.size();
  if (ws.post.size() != L) ws.post.assign(L, MatrixXd());
  for (std::size_t l = 0; l + 1 < L; ++l) {
    const Layer& ly = layers_[l];
    Map<const MatrixXd> W(theta + ly.w_offset, ly.out, ly.in);
    Map<const Eigen::VectorXd> b(theta + ly.b_offset, ly.out);
    MatrixXd& h = ws.post[l + 1];
    h.resize(ly.out, n);
    if (UseLazyProduct(n, ly.out, ly.in)) {  // as Forward: pre-activation, then activation
      if (l == 0) {
        ws.delta.noalias() = W.lazyProduct(x);
      } else {
        ws.delta.noalias() = W.lazyProduct(ws.post[l]);
      }
    } else if (l == 0) {
      ws.delta.noalias() = W * x;
    } else {
      ws.delta.noalias() = W * ws.post[l];
    }
    ws.delta.colwise() += b;
    ActivateOnly(ws.delta, h);
  }
  if (L == 1) {
    OutputLayer(theta, x, x, y);
  } else {
    OutputLayer(theta, x, ws.post[L - 1], y);
  }
}

void Mlp::Forward(const double* theta, const Eigen::Ref<const MatrixXd>& x, Eigen::Ref<MatrixXd> y,
                  Workspace& ws) const {
  const Eigen::Index n = x.cols();
  Prepare(ws, n);
  ws.post[0] = x;
  const std::size_t L = layers_.size();
  for (std::size_t l = 0; l + 1 < L; ++l) {
    const Layer& ly = layers_[l];
    Map<const MatrixXd> W(theta + ly.w_offset, ly.out, ly.in);
    Map<const Eigen::VectorXd> b(theta + ly.b_offset, ly.out);
    if (UseLazyProduct(n, ly.out, ly.in)) {
      ws.delta.noalias() = W.lazyProduct(ws.post[l]);  // pre-activation a_{l+1}
    } else {
      ws.delta.noalias() = W * ws.post[l];
    }
    ws.delta.colwise() += b;
    Activate(ws.delta, ws.post[l + 1], ws.slope[l + 1]);
  }
  OutputLayer(theta, x, ws.post[L - 1], y);
}

void Mlp::ForwardJacobian(const double* theta, const Eigen::Ref<const MatrixXd>& x,
                          Eigen::Ref<MatrixXd> y, const double* row_scale, double* jacobian,
                          Workspace& ws) const {
  Forward(theta, x, y, ws);
  const Eigen::Index n = x.cols();
  const int P = num_parameters_;
  const int O = arch_.outputs;
  const std::size_t L = layers_.size();
  Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(jacobian, n * O, P);
  J.setZero();
  const Layer& out = layers_.back();
  for (int o = 0; o < O; ++o) {
    const double s = row_scale ? row_scale[o] : 1.0;
    // Output layer and linear path: only row o of W_L, b_L and S touch output o.
    for (Eigen::Index b = 0; b < n; ++b) {
      double* row = jacobian + (b * O + o) * P;
      for (int j = 0; j < out.in; ++j) row[out.w_offset + j * O + o] = s * ws.post[L - 1](j, b);
      row[out.b_offset + o] = s;
      if (skip_offset_ >= 0) {
        for (int j = 0; j < arch_.inputs; ++j) row[skip_offset_ + j * O + o] = s * x(j, b);
      }
    }
    if (L == 1) continue;
    // delta_{L-1} = W_L(o, :)^T .* act'(a_{L-1}), then back through the hidden layers.
    Map<const MatrixXd> WL(theta + out.w_offset, out.out, out.in);
    ws.delta = ws.slope[L - 1].array().colwise() * (s * WL.row(o).transpose()).array();
    for (std::size_t l = L - 1; l >= 1; --l) {
      const Layer& ly = layers_[l - 1];  // maps h_{l-1} -> h_l
      for (Eigen::Index b = 0; b < n; ++b) {
        double* row = jacobian + (b * O + o) * P;
        Map<MatrixXd>(row + ly.w_offset, ly.out, ly.in).noalias() =
            ws.delta.col(b) * ws.post[l - 1].col(b).transpose();
        Map<Eigen::VectorXd>(row + ly.b_offset, ly.out) = ws.delta.col(b);
      }
      if (l == 1) break;
      Map<const MatrixXd> W(theta + ly.w_offset, ly.out, ly.in);
      ws.delta_prev.noalias() = W.transpose() * ws.delta;
      ws.delta = ws.delta_prev.cwiseProduct(ws.slope[l - 1]);
    }
  }
}

void Mlp::Backward(const double* theta, const Eigen::Ref<const MatrixXd>& x,
                   const Eigen::Ref<const MatrixXd>& dl_dy, double* grad, Workspace& ws) const {
  const std::size_t L = layers_.size();
  const Layer& out = layers_.back();
  Map<MatrixXd>(grad + out.w_offset, out.out, out.in).noalias() +=
      dl_dy * ws.post[L - 1].transpose();
  Map<Eigen::VectorXd>(grad + out.b_offset, out.out) += dl_dy.rowwise().sum();
  if (skip_offset_ >= 0) {
    Map<MatrixXd>(grad + skip_offset_, arch_.outputs, arch_.inputs).noalias() +=
        dl_dy * x.transpose();
  }
  if (L == 1) return;
  Map<const MatrixXd> WL(theta + out.w_offset, out.out, out.in);
  ws.delta_prev.noalias() = WL.transpose() * dl_dy;
  ws.delta = ws.delta_prev.cwiseProduct(ws.slope[L - 1]);
  for (std::size_t l = L - 1; l >= 1; --l) {
    const Layer& ly = layers_[l - 1];
    Map<MatrixXd>(grad + ly.w_offset, ly.out, ly.in).noalias() +=
        ws.delta * ws.post[l - 1].transpose();
    Map<Eigen::VectorXd>(grad + ly.b_offset, ly.out) += ws.delta.rowwise().sum();
    if (l == 1) break;
    Map<const MatrixXd> W(theta + ly.w_offset, ly.out, ly.in);
    ws.delta_prev.noalias() = W.transpose() * ws.delta;
    ws.delta = ws.delta_prev.cwiseProduct(ws.slope[l - 1]);
  }
}

}  // namespace pcid::predictors
