// The direct/composed consistency channel d_consist (the paper's eq. 1) of the variable-horizon
// direct predictor phi_l (models.h, ConsistencyModel; predictors/causal_mlp.h), evaluated along a
// standardized proposal, the direct/composed residual
//
//   Delta_{h,k,s} = || phi_{h+k}(z~_s, a~_{s:s+h+k-1})
//                      - phi_k(phi_h(z~_s, a~_{s:s+h-1}), a~_{s+h:s+h+k-1}) ||_2            (eq. 1)
//
// for every declared split (h, k), h + k <= K, and every start s = 0..K-h-k of the proposal (the
// proposal's state z~_s and its own commands from s on); then
//
//   d_consist = max_{(h,k)} max_s Delta_{h,k,s} / eps_{h,k},
//   eps_{h,k} = margin Q^lin_quantile(V_{h,k}) + eps,
//
// V_{h,k} every Delta_{h,k,s} of the spread-calibration windows: each split normalised by its own
// tolerance, set on nominal calibration data exactly as c_sr is (eq. 12). The proposal's states
// enter only as the start states z~_s: d_consist asks whether the predictor's direct and composed
// calls agree on this proposal's commands, not whether the proposal's states follow them.
//
// Semantics (the paper's Table 1, row "Direct/composed consistency"):
//   Supports:           direct and composed calls of the same variable-horizon predictor disagree.
//   Does not establish: violation of a physical law or an unsafe task outcome.
//
// phi_l(z, a_{0:l-1}) = z + block l - 1 of g(z, a_0, .., a_{K-1}), any values in the commands after
// a_{l-1} (zeros here): the network is horizon-causal, so they do not enter.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "eval/monitor/models.h"
#include "eval/monitor/window.h"
#include "predictors/selective_predict.h"

namespace pcid::eval {

// Evaluates every split of one model set's variable-horizon predictor on windows of its shape.
// Holds a pointer into the model set (which must outlive it); allocation-free after the first
// window. One per thread.
//
// Each direct call needs only the output blocks h - 1 and h + k - 1 of the splits that start
// there, each composed call only block k - 1, and a block only the network's units and inputs up
// to its horizon: a SelectivePredictor (predictors/selective_predict.h) computes just those, with
// the bits of a full call wherever it can promise them, and full calls are made otherwise.
class ConsistencyEvaluator {
 public:
  explicit ConsistencyEvaluator(const ModelSet& models);

  // max_s Delta_{h,k,s} of split q into raw_max[q], q = 0..splits - 1.
  void Evaluate(const Window& w, double* raw_max);
  // Delta_{h,k,s}, s = 0..K-h-k, of split q for the last evaluated window.
  const Eigen::ArrayXd& values(std::size_t q) const { return delta_[q]; }
  std::size_t num_splits() const { return splits_.size(); }

 private:
  void SelectOutputs();
  void DirectCalls(const Window& w);
  void ComposedCalls(const Window& w);
  void FillInputs(const Window& w, const double* states, std::ptrdiff_t column_stride,
                  std::ptrdiff_t coordinate_stride, const int* first, int k, const int* columns,
                  int n, double* dst) const;

  const NetModel* net_;
  std::vector<ConsistencySplit> splits_;
  int dz_ = 0, da_ = 0, K_ = 0, starts_ = 0;
  // Composed calls: (start s, first horizon h) per inner column; per split, its inner column for
  // each start.
  std::vector<std::pair<int, int>> inner_;
  std::vector<std::vector<int>> inner_of_;
  // The first command each direct (start s) and each composed call reads: s, and s + h.
  std::vector<int> outer_first_, inner_first_;
  Eigen::MatrixXd x_outer_, y_outer_, x_inner_, y_inner_;
  std::optional<predictors::SelectivePredictor> outer_selected_, inner_selected_;
  std::vector<Eigen::ArrayXd> delta_;
  predictors::Mlp::Workspace ws_;
};

// d_consist = max_q raw_max[q] / tolerance[q].
double ConsistencyScore(const double* raw_max, const std::vector<double>& tolerance);

}  // namespace pcid::eval
