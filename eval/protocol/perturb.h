// The six synthetic perturbation operators of the paper's appendix C (Table 2), on a standardized
// window (K + 1 states z~_0..K, K commands a~_0..K-1). Each edits exactly one stream and leaves
// the other bit-identical; entries not named below are unchanged.
//
//   pulse     j in {4..K-7}:  z'_{j+r} = z_{j+r} + rho c^z_2 sin(pi r / 7) v,  r = 0..7   (eq. 27)
//   delay     l = max(1, round(1 + rho)), j in {6..K-1-l}:  z'_k = z_{k-l},  k = j+l..K  (eq. 28)
//   compress  j in {3..K-11}: xi_r = min((1 + 0.35 rho) r, 7), L = floor(xi), H = min(L + 1, 7),
//             w = xi - L:  z'_{j+r} = (1 - w) z_{j+L} + w z_{j+H},  r = 0..7       (eqs. 29-30)
//   rotate    j in {4..K-9}, theta = min(pi, 0.35 rho): increments d_k = z_k - z_{k-1} rotated by
//             R_theta for j <= k <= j+7, kept for k >= j+8; z'_k = z_{j-1} + sum_{r=j..k} d'_r,
//             k = j..K                                                            (eqs. 31-32)
//   reorder   j in {2..K-8}:  a'_{j+r} = (1 + 0.25 rho) a_{j+5-r},  r = 0..5           (eq. 33)
//   shift     j in {2..K-8}:  a'_{j+r} = a_{j+r} + 2.5 rho c^a_1 v,  r = 0..5         (eq. 33)
//
// pcid's T-block families, for PushT's full state (d_z = 5: pusher x, y, block x, y, angle; they
// edit the block's three coordinates b = (x, y, angle) only and refuse other states):
//
//   free_motion  j a start whose transitions j..j+6 have no contact involving the block (the
//                physics' contact list along the recorded episode):
//                b'_{j+r} = b_{j+r} + rho c^z_2 sin(pi r / 7) v,  r = 1..6, v a random unit
//                3-vector: the block moves and turns while nothing touches it, which PushT's
//                physics forbids (with damping 0 the block has no momentum)
//   penetrate    j a start whose transitions j..j+6 all have contact: the block's position moves
//                toward the pusher, (x, y)'_{j+r} = (x, y)_{j+r} + rho c^z_2 sin(pi r / 7) u_{j+r},
//                r = 1..6, u the unit vector from the block's position to the pusher's in data
//                units (mapped into the standardized frame): the disk sinks into the T
//   block_jump   j in {4..K-4}:  b'_k = b_k + rho c^z_1 v,  k = j..K: the pose jumps and stays
//
// with v = g / (||g||_2 + 1e-8), g ~ N(0, I_d) (eq. 26; d = d_z for pulse, d_a for shift). For
// K = 32 the start ranges are the paper's exactly; for another horizon they keep the paper's
// distance from the window's end. With d_z > 2, rotate turns the increments in the plane of the
// first two state coordinates; it needs d_z >= 2. Random draws happen in a fixed order: the start
// j (uniform on its range), then, for pulse and shift only, the components of g in coordinate
// order. A positive label records only that an operator was applied; it is not a
// physical-feasibility label.
#pragma once

#include <array>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include "eval/monitor/empirical.h"
#include "eval/monitor/window.h"
#include "eval/protocol/compat.h"
#include "stats/random.h"

namespace pcid::eval {

enum class Family {
  kPulse,
  kDelay,
  kCompress,
  kRotate,
  kReorder,
  kShift,
  kFreeMotion,
  kPenetrate,
  kBlockJump
};
inline constexpr std::array<Family, 9> kAllFamilies = {
    Family::kPulse, Family::kDelay,      Family::kCompress,  Family::kRotate,   Family::kReorder,
    Family::kShift, Family::kFreeMotion, Family::kPenetrate, Family::kBlockJump};

std::string_view FamilyName(Family f);
std::optional<Family> ParseFamily(std::string_view name);
// True for the families that edit the command stream (reorder, shift); the others edit states.
bool EditsCommands(Family f);
// True for the T-block families (free_motion, penetrate, block_jump): they need d_z = 5.
bool EditsBlock(Family f);
// The contact a start j needs over transitions j..j+6 of the window: none (free_motion), every
// one (penetrate); false for the families that do not depend on contact.
enum class ContactNeed { kAny, kNone, kEvery };
ContactNeed NeedsContact(Family f);
// The starts of `range` whose transitions j..j+6 meet `need`, given contact[t] for transition t
// (frame t to t + 1) of the window.
std::vector<int> StartsWithContact(std::pair<int, int> range, ContactNeed need,
                                   const std::vector<bool>& contact);

// Largest rho every operator accepts at horizon K: the delay's start range {6..K-1-l} is empty
// past l = K - 7.
double MaxRho(int horizon);

// DelayRounding (eval/protocol/compat.h): how round(1 + rho) rounds halves in the delay.

// The inclusive range of the start index j for a family at a given rho and horizon.
std::pair<int, int> StartRange(Family f, double rho, int horizon,
                               DelayRounding rounding = DelayRounding::kHalfAway);
// The delay l = max(1, round(1 + rho)).
int DelaySteps(double rho, DelayRounding rounding = DelayRounding::kHalfAway);

struct OperatorDraw {
  int j = 0;
  Eigen::VectorXd v;  // unit direction; used by pulse (d_z entries) and shift (d_a entries)
};

// Draws j (uniformly on `start_range`), then (pulse, shift, free_motion, block_jump) v, from rng,
// for a window of the given shape. Throws std::invalid_argument for an empty range.
OperatorDraw DrawOperator(Family f, const ProposalShape& shape, std::pair<int, int> start_range,
                          stats::Rng& rng);
// The same with j drawn uniformly among `starts` (non-empty), for the contact families.
OperatorDraw DrawOperator(Family f, const ProposalShape& shape, const std::vector<int>& starts,
                          stats::Rng& rng);
// The same on the family's own StartRange at rho.
OperatorDraw DrawOperator(Family f, double rho, const ProposalShape& shape, stats::Rng& rng,
                          DelayRounding rounding = DelayRounding::kHalfAway);
// Applies the operator with the given draws to w in place. Throws std::invalid_argument if j lies
// outside StartRange or the window cannot take the family (rotate with d_z < 2, the block
// families with d_z != 5). `state_std` (the standardization's z_std + eps) maps penetrate's
// direction from data units into the standardized frame; the other families ignore it.
void ApplyOperator(Family f, double rho, const ReferenceScales& scales, const OperatorDraw& draw,
                   Window& w, DelayRounding rounding = DelayRounding::kHalfAway,
                   const Eigen::RowVectorXd& state_std = {});

}  // namespace pcid::eval
