#include "predictors/mlp.h"

#include <cmath>
#include <stdexcept>

#include "predictors/activation.h"
#include "predictors/kernels.h"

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

const internal::GemmKernel& Gemm() {
  static const internal::GemmKernel gemm = internal::BestGemm();
  return gemm;
}

// out = W X (+ out when accumulate), W rows x cols at w (column-major): Eigen's coefficient-wise
// product where UseLazyProduct holds, else pcid's Gemm kernel (kernels.h), whose sums are in
// input order whatever the processor, its vector width or its caches. out must be sized.
void Product(const double* w, Eigen::Index rows, Eigen::Index cols,
             const Eigen::Ref<const MatrixXd>& X, Eigen::Ref<MatrixXd> out, bool accumulate) {
  const Map<const MatrixXd> W(w, rows, cols);
  if (UseLazyProduct(X.cols(), rows, cols)) {
    if (accumulate) {
      out.noalias() += W.lazyProduct(X);
    } else {
      out.noalias() = W.lazyProduct(X);
    }
    return;
  }
  Gemm()(static_cast<int>(rows), static_cast<int>(X.cols()), static_cast<int>(cols), w, rows,
         X.data(), 1, X.outerStride(), accumulate, out.data(), out.outerStride());
}

// grad += D H^T, D rows x n, H cols x n: the weight gradient of a layer, summed over the batch.
void AddOuterProducts(const Eigen::Ref<const MatrixXd>& D, const Eigen::Ref<const MatrixXd>& H,
                      double* grad) {
  Gemm()(static_cast<int>(D.rows()), static_cast<int>(H.rows()), static_cast<int>(D.cols()),
         D.data(), D.outerStride(), H.data(), H.outerStride(), 1, true, grad, D.rows());
}

// out = W^T D, W rows x cols at w, D rows x n, through W^T packed into `packed`.
void TransposedProduct(const double* w, Eigen::Index rows, Eigen::Index cols,
                       const Eigen::Ref<const MatrixXd>& D, MatrixXd& packed, MatrixXd& out) {
  packed = Map<const MatrixXd>(w, rows, cols).transpose();
  out.resize(cols, D.cols());
  Gemm()(static_cast<int>(cols), static_cast<int>(D.cols()), static_cast<int>(rows), packed.data(),
         cols, D.data(), 1, D.outerStride(), false, out.data(), cols);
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
  const Layer& out = layers_.back();
  Product(theta + out.w_offset, out.out, out.in, last, y, false);
  y.colwise() += Map<const Eigen::VectorXd>(theta + out.b_offset, out.out);
  if (skip_offset_ >= 0) Product(theta + skip_offset_, arch_.outputs, arch_.inputs, x, y, true);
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
    ws.delta.resize(ly.out, n);  // as Forward: pre-activation, then activation
    if (l == 0) {
      Product(W.data(), ly.out, ly.in, x, ws.delta, false);
    } else {
      Product(W.data(), ly.out, ly.in, ws.post[l], ws.delta, false);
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
    ws.delta.resize(ly.out, n);
    Product(W.data(), ly.out, ly.in, ws.post[l], ws.delta, false);  // pre-activation a_{l+1}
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
  AddOuterProducts(dl_dy, ws.post[L - 1], grad + out.w_offset);
  Map<Eigen::VectorXd>(grad + out.b_offset, out.out) += dl_dy.rowwise().sum();
  if (skip_offset_ >= 0) AddOuterProducts(dl_dy, x, grad + skip_offset_);
  if (L == 1) return;
  TransposedProduct(theta + out.w_offset, out.out, out.in, dl_dy, ws.transposed, ws.delta_prev);
  ws.delta = ws.delta_prev.cwiseProduct(ws.slope[L - 1]);
  for (std::size_t l = L - 1; l >= 1; --l) {
    const Layer& ly = layers_[l - 1];
    AddOuterProducts(ws.delta, ws.post[l - 1], grad + ly.w_offset);
    Map<Eigen::VectorXd>(grad + ly.b_offset, ly.out) += ws.delta.rowwise().sum();
    if (l == 1) break;
    TransposedProduct(theta + ly.w_offset, ly.out, ly.in, ws.delta, ws.transposed, ws.delta_prev);
    ws.delta = ws.delta_prev.cwiseProduct(ws.slope[l - 1]);
  }
}

}  // namespace pcid::predictors
