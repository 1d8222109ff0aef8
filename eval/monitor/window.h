// A proposal window q = (z~_{0:K}, a~_{0:K-1}) (paper eq. 3): K + 1 standardized states and K
// standardized commands. Its shape -- state dimension d_z, command dimension d_a, horizon K and
// the history predictor's context length H -- is read at run time (from the config and the data);
// the PushT study has d_z = d_a = 2, K = 32, H = 4.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

namespace pcid::eval {

// The largest state or command dimension pcid accepts.
inline constexpr int kMaxDim = 64;

struct ProposalShape {
  int state_dim = 2;    // d_z
  int command_dim = 2;  // d_a
  int horizon = 32;     // K, transitions per window
  int history = 4;      // H, positions the history predictor sees (appendix A, eq. 21)

  int states() const { return horizon + 1; }
  // Inputs and outputs of the three predictors (appendix A):
  //   one-step   (z~_i, a~_i)                                  -> z~_{i+1} - z~_i
  //   history    (z~_{i-H+1..i}, a~_{i-H..i-1}, a~_i)            -> z~_{i+1} - z~_i
  //   direct     (z~_0, a~_{0..K-1})                            -> z~_{1..K} - z~_0
  int one_step_inputs() const { return state_dim + command_dim; }
  int history_inputs() const { return history * state_dim + (history + 1) * command_dim; }
  int direct_inputs() const { return state_dim + horizon * command_dim; }
  int direct_outputs() const { return horizon * state_dim; }
  // Numbers in one proposal line of `pcid score`: (K + 1) d_z then K d_a.
  int proposal_numbers() const { return states() * state_dim + horizon * command_dim; }

  // True when usable (dimensions in [1, kMaxDim], K >= 14 so that every perturbation operator's
  // start range is non-empty, H >= 1); otherwise false with the reason in *error.
  bool IsValid(std::string* error) const;
  bool operator==(const ProposalShape&) const = default;
};

struct Window {
  Eigen::MatrixXd z;          // (K + 1) x d_z: z~_0 .. z~_K
  Eigen::MatrixXd a;          // K x d_a: a~_0 .. a~_{K-1}
  std::int64_t episode = -1;  // source episode id
  std::int64_t start = -1;    // frame index of z~_0 in that episode

  Window() = default;
  explicit Window(const ProposalShape& s)
      : z(s.states(), s.state_dim), a(s.horizon, s.command_dim) {}
  int horizon() const { return static_cast<int>(a.rows()); }
};

// A matrix as JSON arrays [[x, y, ...], ...] (one array per row), every double printed in its
// shortest form that parses back to the same bits.
std::string MatrixJson(const Eigen::MatrixXd& m);
// Parses JSON of that form; throws std::invalid_argument on a wrong number of rows or columns or a
// non-numeric entry.
Eigen::MatrixXd ParseMatrixJson(const std::string& json, Eigen::Index rows, Eigen::Index cols);

}  // namespace pcid::eval
