// The engineering-constraint channel c_limit: declared limits in the data's own units (pixels for
// PushT), checked on a proposal restored from standardized coordinates (the Standardizer's
// inverse, eq. 4).
//
//   c_limit = max{ max_{i,j} v(z_{i,j}; lo^z_j, hi^z_j),  max_{i,k} v(a_{i,k}; lo^a_k, hi^a_k),
//                  max_{0<=i<K} max(0, ||z_{i+1} - z_i||_2 - D) / D },
//   v(x; lo, hi) = max(0, lo - x, x - hi) / (hi - lo),
//
// over the K + 1 states z_i (d_z coordinates j) and the K commands a_i (d_a coordinates k), with
// [lo, hi] the declared bounds and D the declared per-step displacement limit: every violation
// normalised by its limit's scale (the width of the interval, or D), and 0 when no declared
// limit is violated (or none is declared). So c_limit = 0.1 means a state or command lies a
// tenth of its range outside its bounds, or a step is 10 % longer than D. PushT's defaults are
// its 512 x 512 workspace, [0, 512] for the pusher position and for the position goal, with no
// displacement limit.
//
// Semantics (the paper's Table 1, row "Engineering constraint"):
//   Supports:           a specified state or command violates that constraint under the chosen
//                       model and state estimate.
//   Does not establish: complete safety, correct state estimation, or inevitable task failure.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace pcid::eval {

struct ConstraintLimits {
  // Per coordinate: empty (no bound), one value (every coordinate) or one per coordinate; lower
  // and upper of the same length, lower < upper.
  std::vector<double> state_lower, state_upper;
  std::vector<double> command_lower, command_upper;
  double max_step = 0.0;  // D in data units per sample; 0 = no displacement limit

  // Usable for d_z states and d_a commands; otherwise false with the reason in *error (naming
  // the field as the config and the model file spell it, "limits.<field>").
  bool IsValid(int state_dim, int command_dim, std::string* error) const;
  bool operator==(const ConstraintLimits&) const = default;
};

// c_limit of a proposal in data units: states (K + 1) x d_z, commands K x d_a. Allocation-free.
double LimitScore(const ConstraintLimits& limits, const Eigen::Ref<const Eigen::MatrixXd>& states,
                  const Eigen::Ref<const Eigen::MatrixXd>& commands);

}  // namespace pcid::eval
