// A small multilayer perceptron on Eigen with analytic, batched derivatives.
//
//   h_0 = x,   h_l = act(W_l h_{l-1} + b_l)  (l = 1..L-1),   y = W_L h_{L-1} + b_L + S x
//
// The optional linear path S x ("linear_skip") lets a compact network represent the linear part
// of a dynamics map exactly and spend its hidden units on the rest. All parameters live in one
// flat vector theta: for each layer W_l (out x in, column-major) then b_l; then S (outputs x
// inputs, column-major). Nothing in the evaluation loops allocates once a Workspace has seen the
// batch size.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <string_view>
#include <vector>

namespace pcid::predictors {

enum class Activation { kTanh, kSilu };
std::optional<Activation> ParseActivation(std::string_view name);  // "tanh" | "silu"
std::string_view ActivationName(Activation a);

struct MlpArchitecture {
  int inputs = 0;
  std::vector<int> hidden;  // hidden-layer widths; empty = linear model
  int outputs = 0;
  Activation activation = Activation::kTanh;
  bool linear_skip = true;
};

class Mlp {
 public:
  struct Layer {
    int in = 0, out = 0;
    int w_offset = 0, b_offset = 0;
  };

  // Per-batch activations and derivatives, reused across calls.
  struct Workspace {
    std::vector<Eigen::MatrixXd> post;   // h_l, l = 0..L-1 (h_0 is a copy of x)
    std::vector<Eigen::MatrixXd> slope;  // act'(a_l), l = 1..L-1
    Eigen::MatrixXd delta, delta_prev;
    Eigen::MatrixXd transposed;  // a layer's W^T, packed for Backward's product
  };

  explicit Mlp(MlpArchitecture architecture);

  const MlpArchitecture& architecture() const { return arch_; }
  int num_parameters() const { return num_parameters_; }
  const std::vector<Layer>& layers() const { return layers_; }
  int skip_offset() const { return skip_offset_; }  // -1 without a linear path

  // y (outputs x n) for inputs x (inputs x n).
  void Forward(const double* theta, const Eigen::Ref<const Eigen::MatrixXd>& x,
               Eigen::Ref<Eigen::MatrixXd> y, Workspace& ws) const;

  // The same outputs as Forward, bit for bit, without the activation slopes that Backward and
  // ForwardJacobian need: what online scoring and rollouts use.
  void Predict(const double* theta, const Eigen::Ref<const Eigen::MatrixXd>& x,
               Eigen::Ref<Eigen::MatrixXd> y, Workspace& ws) const;

  // True when Predict on `batch` columns forms every product of every layer coefficient-wise:
  // each output summed from zero over its inputs in order, each product and sum rounded on its
  // own (Eigen's lazyProduct). Then SelectivePredictor (selective_predict.h) gives its bits.
  bool PredictsCoefficientwise(Eigen::Index batch) const;

  // Forward, then the Jacobian dy/dtheta into `jacobian`, row-major with num_parameters()
  // columns and one row per (sample b, output o), row index b * outputs + o, each row scaled by
  // row_scale[o] (pass nullptr for 1).
  void ForwardJacobian(const double* theta, const Eigen::Ref<const Eigen::MatrixXd>& x,
                       Eigen::Ref<Eigen::MatrixXd> y, const double* row_scale, double* jacobian,
                       Workspace& ws) const;

  // After Forward on the same x and ws: adds (dL/dy) backpropagated, i.e. dL/dtheta, into grad.
  void Backward(const double* theta, const Eigen::Ref<const Eigen::MatrixXd>& x,
                const Eigen::Ref<const Eigen::MatrixXd>& dl_dy, double* grad, Workspace& ws) const;

  // Glorot-uniform hidden weights from `uniform01` draws, zero biases, output weights scaled by
  // output_scale, S zero.
  template <typename Uniform01>
  void Initialize(Uniform01&& uniform01, double output_scale, double* theta) const {
    for (int i = 0; i < num_parameters_; ++i) theta[i] = 0.0;
    for (std::size_t l = 0; l < layers_.size(); ++l) {
      const Layer& L = layers_[l];
      const double a =
          std::sqrt(6.0 / (L.in + L.out)) * (l + 1 == layers_.size() ? output_scale : 1.0);
      for (int i = 0; i < L.in * L.out; ++i) theta[L.w_offset + i] = a * (2.0 * uniform01() - 1.0);
    }
  }

 private:
  void Prepare(Workspace& ws, Eigen::Index n) const;
  void Activate(const Eigen::MatrixXd& pre, Eigen::MatrixXd& post, Eigen::MatrixXd& slope) const;
  // post = act(pre) only: the same values as Activate's post.
  void ActivateOnly(const Eigen::MatrixXd& pre, Eigen::MatrixXd& post) const;
  // y = W_L h_{L-1} + b_L + S x, the output layer shared by Forward and Predict.
  void OutputLayer(const double* theta, const Eigen::Ref<const Eigen::MatrixXd>& x,
                   const Eigen::Ref<const Eigen::MatrixXd>& last,
                   Eigen::Ref<Eigen::MatrixXd> y) const;

  MlpArchitecture arch_;
  std::vector<Layer> layers_;
  int skip_offset_ = -1;
  int num_parameters_ = 0;
};

}  // namespace pcid::predictors
