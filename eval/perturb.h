// The six synthetic perturbation operators of the paper's appendix C, on a standardized window
// (33 positions z~_0..32, 32 goals a~_0..31). Each edits exactly one stream and leaves the other
// bit-identical; entries not named below are unchanged.
//
//   pulse     j in {4..25}:  z'_{j+r} = z_{j+r} + rho c^z_2 sin(pi r / 7) v,  r = 0..7  (eq. C.2)
//   delay     l = max(1, round(1 + rho)), j in {6..31-l}:  z'_k = z_{k-l},  k = j+l..32
//   compress  j in {3..21}: xi_r = min((1 + 0.35 rho) r, 7), L = floor(xi), H = min(L + 1, 7),
//             w = xi - L:  z'_{j+r} = (1 - w) z_{j+L} + w z_{j+H},  r = 0..7
//   rotate    j in {4..23}, theta = min(pi, 0.35 rho): increments d_k = z_k - z_{k-1} rotated by
//             R_theta for j <= k <= j+7, kept for k >= j+8; z'_k = z_{j-1} + sum_{r=j..k} d'_r,
//             k = j..32
//   reorder   j in {2..24}:  a'_{j+r} = (1 + 0.25 rho) a_{j+5-r},  r = 0..5
//   shift     j in {2..24}:  a'_{j+r} = a_{j+r} + 2.5 rho c^a_1 v,  r = 0..5
//
// with v = g / (||g||_2 + 1e-8), g ~ N(0, I_2). Random draws happen in a fixed order: the start j
// (uniform on its range), then, for pulse and shift only, the two components of g. A positive
// label records only that an operator was applied; it is not a physical-feasibility label.
#pragma once

#include <array>
#include <optional>
#include <string_view>

#include "eval/empirical.h"
#include "eval/random.h"
#include "eval/window.h"

namespace pcid::eval {

enum class Family { kPulse, kDelay, kCompress, kRotate, kReorder, kShift };
inline constexpr std::array<Family, 6> kAllFamilies = {Family::kPulse,    Family::kDelay,
                                                       Family::kCompress, Family::kRotate,
                                                       Family::kReorder,  Family::kShift};
// Largest rho every operator accepts: the delay's start range {6..31-l} is empty past l = 25.
inline constexpr double kMaxRho = 24.0;

std::string_view FamilyName(Family f);
std::optional<Family> ParseFamily(std::string_view name);
// True for the families that edit the goal stream (reorder, shift); the others edit positions.
bool EditsCommands(Family f);

// The inclusive range of the start index j for a family at a given rho.
std::pair<int, int> StartRange(Family f, double rho);
// The delay l = max(1, round(1 + rho)) (round half away from zero).
int DelaySteps(double rho);

struct OperatorDraw {
  int j = 0;
  Eigen::Vector2d v = Eigen::Vector2d::Zero();  // unit direction; used by pulse and shift
};

// Draws j, then (pulse, shift) v, from rng.
OperatorDraw DrawOperator(Family f, double rho, Rng& rng);
// Applies the operator with the given draws to w in place. Throws std::invalid_argument if j lies
// outside StartRange.
void ApplyOperator(Family f, double rho, const ReferenceScales& scales, const OperatorDraw& draw,
                   Window& w);

}  // namespace pcid::eval
