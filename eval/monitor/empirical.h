// Empirical-variation scores (paper section 3.1): forward differences (eq. 5), r^z_p and r^a_p
// against the reference scales (eqs. 6-7), and r_pair (appendix B).
//
// Channel semantics (the paper's Table 1, row "Empirical difference scale"):
//   Supports:          at least one standardized sample-index difference of the proposal is large
//                      relative to a train-split reference scale.
//   Does not establish: physical velocity, acceleration, jerk or infeasibility (differences are of
//                      standardized coordinates per sample index, without units or powers of the
//                      sampling interval), nor a calibrated window-level tail probability.
//
// Channels:
//   rz1, rz2, rz3  r^z_p = max_{0<=i<=K-p} ||Delta^p z~_i||_2 / c^z_p            (eq. 6)
//   ra1, ra2       r^a_p = max_{0<=i<=K-1-p} ||Delta^p a~_i||_2 / c^a_p          (eq. 7)
//   r_state        R_state = max_p r^z_p;   r_cmd  R_cmd = max_p r^a_p
//   r_pair         max_{i<j} ||z~_j - z~_i||_2 / ((j - i) c^z_1 + eta), eta = 0.1 c^z_1 (app. B).
//                  Never exceeds rz1, so it cannot change a maximum that contains rz1; it may rank
//                  windows differently on its own. It is not a forward-reachable-set computation.
// with Delta^p the forward difference of order p (eq. 5).
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "eval/monitor/window.h"

namespace pcid::eval {

// Reference scales c^z_p = margin * Q^lin_quantile(V^z_p) + eps (eq. 6) and likewise c^a_p
// (eq. 7), fitted on the train split by the protocol.
struct ReferenceScales {
  std::array<double, 3> cz{1.0, 1.0, 1.0};  // c^z_1, c^z_2, c^z_3
  std::array<double, 2> ca{1.0, 1.0};       // c^a_1, c^a_2
  double eta = 0.1;                         // r_pair offset, pair_eta * c^z_1
};

struct EmpiricalScores {
  std::array<double, 3> rz{};
  std::array<double, 2> ra{};
  double r_state = 0.0;
  double r_cmd = 0.0;
  double r_pair = 0.0;
};

// Allocation-free; O(K^2 d_z) for r_pair, O(K d) for the rest.
EmpiricalScores ComputeEmpiricalScores(const Window& w, const ReferenceScales& scales);

// ||Delta^p x_i||_2 for i = 0 .. rows - 1 - p of a sequence of row vectors (eq. 5), appended to
// out.
void AppendDifferenceNorms(const Eigen::Ref<const Eigen::MatrixXd>& x, int p,
                           std::vector<double>& out);

}  // namespace pcid::eval
