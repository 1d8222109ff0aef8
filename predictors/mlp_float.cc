#include "predictors/mlp_float.h"

#include <cmath>
#include <stdexcept>
#include <thread>

#include "predictors/kernels.h"
#include "stats/parallel.h"

namespace pcid::predictors {

using Eigen::Index;
using Eigen::Map;
using Eigen::MatrixXf;
using Eigen::VectorXf;

namespace {

const internal::SgemmKernel& Sgemm() {
  static const internal::SgemmKernel sgemm = internal::BestSgemm();
  return sgemm;
}

// out = W X (+ out when accumulate, then out is already rows x X.cols()), W rows x cols at w:
// pcid's float product (kernels.h), whose sums are in input order whatever the processor.
void Product(const float* w, Index rows, Index cols, const MatrixXf& X, MatrixXf& out,
             bool accumulate) {
  if (!accumulate) out.resize(rows, X.cols());
  Sgemm()(static_cast<int>(rows), static_cast<int>(X.cols()), static_cast<int>(cols), w, rows,
          X.data(), 1, X.rows(), accumulate, out.data(), rows);
}

// grad (D.rows() x H.rows(), column-major) += D H^T.
void AddOuterProducts(const MatrixXf& D, const MatrixXf& H, float* grad) {
  Sgemm()(static_cast<int>(D.rows()), static_cast<int>(H.rows()), static_cast<int>(D.cols()),
          D.data(), D.rows(), H.data(), H.rows(), 1, true, grad, D.rows());
}

// out = W^T D, W rows x cols at w, through W^T packed into `packed`.
void TransposedProduct(const float* w, Index rows, Index cols, const MatrixXf& D, MatrixXf& packed,
                       MatrixXf& out) {
  packed = Map<const MatrixXf>(w, rows, cols).transpose();
  out.resize(cols, D.cols());
  Sgemm()(static_cast<int>(cols), static_cast<int>(D.cols()), static_cast<int>(rows), packed.data(),
          cols, D.data(), 1, D.rows(), false, out.data(), cols);
}

}  // namespace

FloatLeastSquares::FloatLeastSquares(const Mlp* mlp, const Eigen::MatrixXd& x,
                                     const Eigen::MatrixXd& t, const Eigen::VectorXd* weights,
                                     double l2, int batch_size, int num_threads)
    : mlp_(mlp),
      x_(x.cast<float>()),
      t_(t.cast<float>()),
      l2_(l2),
      batch_size_(batch_size),
      num_threads_(num_threads) {
  if (batch_size_ < 1 || num_threads_ < 1) {
    throw std::invalid_argument("FloatLeastSquares: batch_size and num_threads must be >= 1");
  }
  if (weights) weights_ = weights->cast<float>();
  const Index batches = (x_.cols() + batch_size_ - 1) / batch_size_;
  batch_cost_.assign(static_cast<std::size_t>(batches), 0.0);
  batch_grad_.assign(static_cast<std::size_t>(batches), VectorXf(mlp_->num_parameters()));
  workspaces_.resize(static_cast<std::size_t>(num_threads_));
}

bool FloatLeastSquares::Evaluate(const double* theta, double* cost_out, double* gradient) const {
  const int P = mlp_->num_parameters();
  theta_ = Map<const Eigen::VectorXd>(theta, P).cast<float>();
  const Index n = x_.cols();
  const auto batches = static_cast<Index>(batch_cost_.size());
  auto work = [&](int thread) {
    for (Index k = thread; k < batches; k += num_threads_) {
      const Index begin = k * batch_size_;
      Batch(begin, std::min<Index>(batch_size_, n - begin), workspaces_[thread],
            &batch_cost_[static_cast<std::size_t>(k)], batch_grad_[static_cast<std::size_t>(k)]);
    }
  };
  if (num_threads_ == 1 || batches == 1) {
    work(0);
  } else {  // task t: every num_threads_-th batch from t, in workspace t
    stats::ParallelFor(num_threads_, num_threads_,
                       [&](std::int64_t t) { work(static_cast<int>(t)); });
  }
  Map<const Eigen::VectorXd> th(theta, P);
  double cost = 0.5 * l2_ * th.squaredNorm();
  for (double c : batch_cost_) cost += c;  // batch order: independent of the threads
  if (gradient) {
    Map<Eigen::VectorXd> g(gradient, P);
    g = l2_ * th;
    for (const VectorXf& bg : batch_grad_) g += bg.cast<double>();
  }
  *cost_out = cost;
  return std::isfinite(cost);
}

void FloatLeastSquares::Batch(Index begin, Index m, Workspace& ws, double* cost,
                              VectorXf& grad) const {
  Forward(begin, m, ws);
  // ws.y becomes the residual, then dF/dy = w (y - t).
  ws.y -= t_.middleCols(begin, m);
  if (weights_.size() > 0) {
    *cost = 0.5 * (ws.y.array().square().colwise() * weights_.array()).cast<double>().sum();
    ws.y = ws.y.array().colwise() * weights_.array();
  } else {
    *cost = 0.5 * ws.y.cast<double>().squaredNorm();
  }
  grad.setZero();
  Backward(ws, grad);
}

// tanh and SiLU with their slopes, in float (Eigen's vectorized tanh and logistic).
void FloatLeastSquares::Activate(const MatrixXf& pre, MatrixXf& post, MatrixXf& slope) const {
  if (mlp_->architecture().activation == Activation::kTanh) {
    post = pre.array().tanh();
    slope = 1.0f - post.array().square();
  } else {
    slope = pre.array().logistic();  // s = sigma(a)
    post = pre.array() * slope.array();
    slope = slope.array() * (1.0f + pre.array() * (1.0f - slope.array()));
  }
}

void FloatLeastSquares::Forward(Index begin, Index m, Workspace& ws) const {
  const std::vector<Mlp::Layer>& layers = mlp_->layers();
  const std::size_t L = layers.size();
  ws.post.resize(L);
  ws.slope.resize(L);
  ws.post[0] = x_.middleCols(begin, m);
  for (std::size_t l = 0; l + 1 < L; ++l) {
    const Mlp::Layer& ly = layers[l];
    Map<const VectorXf> b(theta_.data() + ly.b_offset, ly.out);
    Product(theta_.data() + ly.w_offset, ly.out, ly.in, ws.post[l], ws.delta, false);
    ws.delta.colwise() += b;
    Activate(ws.delta, ws.post[l + 1], ws.slope[l + 1]);
  }
  const Mlp::Layer& out = layers.back();
  Product(theta_.data() + out.w_offset, out.out, out.in, ws.post[L - 1], ws.y, false);
  ws.y.colwise() += Map<const VectorXf>(theta_.data() + out.b_offset, out.out);
  if (mlp_->skip_offset() >= 0) {
    const MlpArchitecture& a = mlp_->architecture();
    Product(theta_.data() + mlp_->skip_offset(), a.outputs, a.inputs, ws.post[0], ws.y, true);
  }
}

// ws.y holds dF/dy; accumulates dF/dtheta into grad (as Mlp::Backward, in float).
void FloatLeastSquares::Backward(Workspace& ws, VectorXf& grad) const {
  const std::vector<Mlp::Layer>& layers = mlp_->layers();
  const std::size_t L = layers.size();
  const Mlp::Layer& out = layers.back();
  AddOuterProducts(ws.y, ws.post[L - 1], grad.data() + out.w_offset);
  Map<VectorXf>(grad.data() + out.b_offset, out.out) += ws.y.rowwise().sum();
  if (mlp_->skip_offset() >= 0)
    AddOuterProducts(ws.y, ws.post[0], grad.data() + mlp_->skip_offset());
  if (L == 1) return;
  TransposedProduct(theta_.data() + out.w_offset, out.out, out.in, ws.y, ws.transposed,
                    ws.delta_prev);
  ws.delta = ws.delta_prev.cwiseProduct(ws.slope[L - 1]);
  for (std::size_t l = L - 1; l >= 1; --l) {
    const Mlp::Layer& ly = layers[l - 1];
    AddOuterProducts(ws.delta, ws.post[l - 1], grad.data() + ly.w_offset);
    Map<VectorXf>(grad.data() + ly.b_offset, ly.out) += ws.delta.rowwise().sum();
    if (l == 1) break;
    TransposedProduct(theta_.data() + ly.w_offset, ly.out, ly.in, ws.delta, ws.transposed,
                      ws.delta_prev);
    ws.delta = ws.delta_prev.cwiseProduct(ws.slope[l - 1]);
  }
}

}  // namespace pcid::predictors
