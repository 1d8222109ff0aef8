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
  // column that needs none). The weights the selected rows read are copied (packed) from theta
  // now, except a layer's first rows in a matrix whose columns are a multiple of the packing,
  // which are read in place: the network and theta must outlive the predictor, unchanged.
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

  // The same with the batch along the rows: xt is columns x inputs (column k: input k over the
  // batch), yt columns x outputs; yt(c, r) for every r in rows[c]. No transposition is made: a
  // batch laid out this way is copied row by row.
  void PredictTransposed(const Eigen::Ref<const Eigen::MatrixXd>& xt,
                         Eigen::Ref<Eigen::MatrixXd> yt);

  // The same with the inputs written by `fill(k, columns, n, dst)`: input k of column columns[j]
  // to dst[j], j < n, called for every k below the group's inputs_read, instead of read from a
  // matrix.
  template <typename Fill>
  void PredictFrom(const Fill& fill, Eigen::Ref<Eigen::MatrixXd> y) {
    for (Group& g : groups_) {
      const auto n = static_cast<int>(g.columns.size());
      for (int k = 0; k < g.inputs; ++k) {
        fill(k, g.columns.data(), n, g.x.data() + static_cast<std::ptrdiff_t>(k) * g.ld);
      }
      Evaluate(g);
      Scatter(g, y);
    }
  }

  int inputs_read(std::size_t column) const;
  // Multiply-adds per batch, over every group (padding lanes included).
  long multiply_adds() const;

 private:
  // One weight matrix's selected rows, packed input by input (kernels.h): weights()[k np + i] is
  // the weight of selected row i on input k, read over its first prefix[i] inputs; bias()[i] its
  // bias (null for none). Where the rows are the matrix's first ones and its column length a
  // multiple of the packing, the network's own column-major matrix is that layout already and is
  // read in place (shared by every group); otherwise the rows are copied.
  struct Step {
    std::vector<int> prefix;
    std::ptrdiff_t np = 0;
    std::vector<double> packed, packed_bias;
    const double* in_place = nullptr;  // the network's matrix, when not packed
    const double* in_place_bias = nullptr;
    const double* weights() const { return in_place ? in_place : packed.data(); }
    const double* bias() const {
      if (in_place) return in_place_bias;
      return packed_bias.empty() ? nullptr : packed_bias.data();
    }
  };
  // The columns that select one set of output rows, and what they need. One column runs its
  // lanes across the rows (ld = 1), several across the columns (ld: their number, made even).
  struct Group {
    std::vector<int> columns;
    std::vector<int> rows;  // the selected output rows
    int ld = 0;
    int inputs = 0;  // leading inputs read
    std::vector<Step> hidden;
    Step out, skip;  // skip: the linear path, empty without one
    Eigen::VectorXd x, y;
    std::vector<Eigen::VectorXd> h;
  };

  Step Pack(const double* W, int stride, const double* b, const std::vector<int>& rows,
            const std::vector<int>& prefix) const;
  Group Plan(const std::vector<int>& rows) const;
  void Evaluate(Group& g) const;
  // y(r, c) for the group's columns c and rows r.
  void Scatter(const Group& g, Eigen::Ref<Eigen::MatrixXd> y) const;

  const Mlp* mlp_;
  const double* theta_;
  std::vector<std::vector<int>> prefixes_;  // per layer, per row: one past its last nonzero
  std::vector<int> skip_prefix_;
  std::vector<Group> groups_;
  std::vector<int> group_of_;  // per column: its group, -1 for none
};

}  // namespace pcid::predictors
