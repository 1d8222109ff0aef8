// Empirical-variation scores (paper section 3.1, eqs. 3-5, and appendix B).
//
// Channel semantics (the paper's Table 1, row "Empirical difference scale"):
//   Supports:          at least one standardized sample-index difference of the proposal is large
//                      relative to a train-split reference scale.
//   Does not establish: physical velocity, acceleration, jerk or infeasibility (differences are of
//                      standardized coordinates per sample index, without units or powers of the
//                      sampling interval), nor a calibrated window-level tail probability.
//
// Channels:
//   rz1, rz2, rz3  r^z_p = max_{0<=i<=K-p} ||Delta^p z~_i||_2 / c^z_p            (eq. 4)
//   ra1, ra2       r^a_p = max_{0<=i<=K-1-p} ||Delta^p a~_i||_2 / c^a_p          (eq. 5)
//   r_state        R_state = max_p r^z_p;   r_cmd  R_cmd = max_p r^a_p
//   r_pair         max_{i<j} ||z~_j - z~_i||_2 / ((j - i) c^z_1 + eta), eta = 0.1 c^z_1 (app. B).
//                  Never exceeds rz1, so it cannot change a maximum that contains rz1; it may rank
//                  windows differently on its own. It is not a forward-reachable-set computation.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "eval/dataset.h"
#include "eval/window.h"

namespace pcid::eval {

// Reference scales c^z_p = margin * Q^lin_quantile(V^z_p) + eps (eq. 4) and likewise c^a_p (eq. 5).
struct ReferenceScales {
  std::array<double, 3> cz{1.0, 1.0, 1.0};  // c^z_1, c^z_2, c^z_3
  std::array<double, 2> ca{1.0, 1.0};       // c^a_1, c^a_2
  double eta = 0.1;                         // r_pair offset, pair_eta * c^z_1
};

struct ReferenceScaleOptions {
  double margin = 1.25;
  double quantile = 0.995;
  double epsilon = 1e-6;
  double pair_eta = 0.1;
};

// V^z_p holds ||Delta^p z~_i|| over every standardized training episode and every index where the
// difference is defined (all frames of the episode); V^a_p likewise over the episode's commands.
ReferenceScales FitReferenceScales(std::span<const Episode* const> standardized_train,
                                   const ReferenceScaleOptions& options);

struct EmpiricalScores {
  std::array<double, 3> rz{};
  std::array<double, 2> ra{};
  double r_state = 0.0;
  double r_cmd = 0.0;
  double r_pair = 0.0;
};

// Allocation-free; O(K^2) for r_pair, O(K) for the rest.
EmpiricalScores ComputeEmpiricalScores(const Window& w, const ReferenceScales& scales);

// ||Delta^p x_i||_2 for i = 0 .. rows - 1 - p of a two-column sequence (eq. 3), appended to out.
void AppendDifferenceNorms(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 2>>& x,
                           int p, std::vector<double>& out);

}  // namespace pcid::eval
