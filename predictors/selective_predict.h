// Selected outputs of an Mlp (mlp.h) over a batch, computed with only the work they need and with
// Mlp::Predict's bits.
//
// Every weight row (a hidden unit, an output, a row of the linear path S) has a prefix p: one past
// its last nonzero weight, so that the row reads its first p inputs only. An output row then needs
// the first p units of the last hidden layer, those units the prefixes of the layer before, and so
// on down to the inputs; nothing else is computed. Columns of a batch that select the same output
// rows are evaluated together, the vector lanes running over the columns.
//
// For a horizon-causal network (causal_mlp.h), whose units are ordered by degree, output block
// h - 1 needs only the units and inputs of degree <= h: the direct/composed check (eq. 1, in
// eval/monitor/consistency.h), which reads one or a few blocks per call, does a small fraction of
// a full evaluation's work. For a dense network (the ensemble members) every prefix is full and
// only the batch layout differs.
//
// Bits: every sum runs from zero over the row's prefix in input order, each product and each sum
// rounded on its own, then the bias is added, then (for outputs) the linear path's own sum: the
// operations and order of Mlp::Predict wherever Mlp::PredictsCoefficientwise(batch) holds. The
// terms left out are products with exact zeros, so the selected outputs equal Predict's bit for
// bit there (an exactly zero sum may differ in its sign only). Where Predict uses GEMM's blocked
// order instead, the two agree to rounding, not bit for bit; callers that promise Predict's bits
// check PredictsCoefficientwise first.
//
// What it is not: a sparse-matrix library. Zeros inside a row's prefix are multiplied as usual.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "predictors/mlp.h"

namespace pcid::predictors {

class SelectivePredictor {
 public:
  // rows[c]: the output rows column c of every batch needs (any order, no duplicates; empty for a
  // column that needs none). theta is read when predicting, so it must outlive the predictor;
  // the prefixes are those of theta's values now.
  SelectivePredictor(const Mlp& mlp, const double* theta,
                     const std::vector<std::vector<int>>& rows);

  // True when Predict here gives Mlp::Predict's bits for a batch of `batch` columns: Predict
  // forms its products coefficient-wise (Mlp::PredictsCoefficientwise) and every hidden layer's
  // activations fill whole vector pairs (an odd last element takes Eigen's scalar exp there).
  static bool GivesPredictBits(const Mlp& mlp, Eigen::Index batch);

  // y(r, c) = Mlp::Predict(theta, x)(r, c) for every r in rows[c]; every other entry of y is left
  // as it is. x is inputs x columns, y outputs x columns, columns = rows.size(); only the first
  // inputs_read(c) entries of column c of x are read. Allocation-free.
  void Predict(const Eigen::Ref<const Eigen::MatrixXd>& x, Eigen::Ref<Eigen::MatrixXd> y);

  int inputs_read(std::size_t column) const;
  // Multiply-adds per batch, over every group (padding lanes included).
  long multiply_adds() const;

 private:
  // One weight matrix's selected rows: row i of the step is row rows[i] of W (column-major,
  // `stride` rows), read over its first prefix[i] inputs.
  struct Step {
    const double* W = nullptr;
    const double* b = nullptr;
    int stride = 0;
    std::vector<int> rows, prefix;
  };
  // The columns that select one set of output rows, and what they need.
  struct Group {
    std::vector<int> columns;
    int ld = 0;      // columns padded to a multiple of the widest vector
    int inputs = 0;  // leading inputs read
    std::vector<Step> hidden;
    Step out, skip;  // skip: the linear path, empty without one
    Eigen::VectorXd x, y, t;
    std::vector<Eigen::VectorXd> h;
  };

  Group Plan(const std::vector<int>& rows) const;
  void Evaluate(Group& g) const;

  const Mlp* mlp_;
  const double* theta_;
  std::vector<std::vector<int>> prefixes_;  // per layer, per row: one past its last nonzero
  std::vector<int> skip_prefix_;
  std::vector<Group> groups_;
  std::vector<int> group_of_;  // per column: its group, -1 for none
};

}  // namespace pcid::predictors
