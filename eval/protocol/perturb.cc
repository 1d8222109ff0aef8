#include "eval/protocol/perturb.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace pcid::eval {
namespace {

void Pulse(double rho, const ReferenceScales& scales, const OperatorDraw& draw,
           const Eigen::MatrixXd& z, Window& w) {
  // r = 0 and r = 7 have zero offset; they are skipped rather than added as sin(pi) ~ 1e-16, so
  // exactly six entries change and the segment ends stay bit-identical.
  const int j = draw.j;
  for (int r = 1; r <= 6; ++r) {
    w.z.row(j + r) = z.row(j + r) +
                     rho * scales.cz[1] * std::sin(std::numbers::pi * r / 7.0) * draw.v.transpose();
  }
}

void Compress(double rho, int j, const Eigen::MatrixXd& z, Window& w) {
  const double rate = 1.0 + 0.35 * rho;
  for (int r = 0; r <= 7; ++r) {
    const double xi = std::min(rate * r, 7.0);
    const int low = static_cast<int>(std::floor(xi));
    const int high = std::min(low + 1, 7);
    const double wgt = xi - low;
    w.z.row(j + r) = (1.0 - wgt) * z.row(j + low) + wgt * z.row(j + high);
  }
}

// Rotates the increments in the plane of the first two state coordinates.
void Rotate(double rho, int j, const Eigen::MatrixXd& z, Window& w) {
  const double theta = std::min(std::numbers::pi, 0.35 * rho);
  Eigen::Matrix2d rot;
  rot << std::cos(theta), -std::sin(theta), std::sin(theta), std::cos(theta);
  Eigen::RowVectorXd acc = z.row(j - 1), delta;
  for (int k = j; k <= w.horizon(); ++k) {
    delta = z.row(k) - z.row(k - 1);
    if (k <= j + 7) {
      const Eigen::Vector2d turned = rot * Eigen::Vector2d(delta[0], delta[1]);
      delta[0] = turned[0];
      delta[1] = turned[1];
    }
    acc += delta;
    w.z.row(k) = acc;
  }
}

// v (eq. 26) for the families that draw a direction, after j.
void DrawDirection(Family f, const ProposalShape& shape, stats::Rng& rng, OperatorDraw& d) {
  if (f == Family::kPulse || f == Family::kShift || f == Family::kFreeMotion ||
      f == Family::kBlockJump) {
    const int dims = f == Family::kPulse   ? shape.state_dim
                     : f == Family::kShift ? shape.command_dim
                                           : 3;
    Eigen::VectorXd g(dims);
    for (int c = 0; c < dims; ++c) g[c] = rng.Normal();
    d.v = g / (g.norm() + 1e-8);
  }
}

constexpr int kBlock = 2;  // the block's first coordinate in PushT's full state

void FreeMotion(double rho, const ReferenceScales& scales, const OperatorDraw& draw,
                const Eigen::MatrixXd& z, Window& w) {
  for (int r = 1; r <= 6; ++r) {  // r = 0 and r = 7 unchanged, as pulse
    w.z.row(draw.j + r).segment<3>(kBlock) =
        z.row(draw.j + r).segment<3>(kBlock) +
        rho * scales.cz[1] * std::sin(std::numbers::pi * r / 7.0) * draw.v.transpose();
  }
}

// The block's position toward the pusher's, the direction taken in data units.
void Penetrate(double rho, const ReferenceScales& scales, int j, const Eigen::RowVectorXd& sd,
               const Eigen::MatrixXd& z, Window& w) {
  if (sd.size() != z.cols()) throw std::invalid_argument("penetrate needs the state's stds");
  for (int r = 1; r <= 6; ++r) {
    const Eigen::RowVector2d to_pusher =
        z.row(j + r).head<2>().cwiseProduct(sd.head<2>()) -
        z.row(j + r).segment<2>(kBlock).cwiseProduct(sd.segment<2>(kBlock));
    const Eigen::RowVector2d u = to_pusher / (to_pusher.norm() + 1e-8);  // data units
    w.z.row(j + r).segment<2>(kBlock) = z.row(j + r).segment<2>(kBlock) +
                                        rho * scales.cz[1] * std::sin(std::numbers::pi * r / 7.0) *
                                            u.cwiseQuotient(sd.segment<2>(kBlock)).normalized();
  }
}

}  // namespace

std::string_view FamilyName(Family f) {
  switch (f) {
    case Family::kPulse:
      return "pulse";
    case Family::kDelay:
      return "delay";
    case Family::kCompress:
      return "compress";
    case Family::kRotate:
      return "rotate";
    case Family::kReorder:
      return "reorder";
    case Family::kShift:
      return "shift";
    case Family::kFreeMotion:
      return "free_motion";
    case Family::kPenetrate:
      return "penetrate";
    case Family::kBlockJump:
      return "block_jump";
  }
  return "?";
}

std::optional<Family> ParseFamily(std::string_view name) {
  for (Family f : kAllFamilies) {
    if (FamilyName(f) == name) return f;
  }
  return std::nullopt;
}

bool EditsCommands(Family f) { return f == Family::kReorder || f == Family::kShift; }

bool EditsBlock(Family f) {
  return f == Family::kFreeMotion || f == Family::kPenetrate || f == Family::kBlockJump;
}

ContactNeed NeedsContact(Family f) {
  return f == Family::kFreeMotion  ? ContactNeed::kNone
         : f == Family::kPenetrate ? ContactNeed::kEvery
                                   : ContactNeed::kAny;
}

std::vector<int> StartsWithContact(std::pair<int, int> range, ContactNeed need,
                                   const std::vector<bool>& contact) {
  std::vector<int> out;
  for (int j = range.first; j <= range.second; ++j) {
    bool ok = true;
    for (int t = j; ok && t <= j + 6; ++t) {
      const bool touched = std::size_t(t) < contact.size() && contact[std::size_t(t)];
      ok = need == ContactNeed::kAny || (need == ContactNeed::kNone ? !touched : touched);
    }
    if (ok) out.push_back(j);
  }
  return out;
}

double MaxRho(int horizon) { return horizon - 8.0; }

int DelaySteps(double rho, DelayRounding rounding) {
  // std::nearbyint rounds halves to even in the default rounding mode.
  const double r =
      rounding == DelayRounding::kHalfEven ? std::nearbyint(1.0 + rho) : std::round(1.0 + rho);
  return std::max(1, static_cast<int>(r));
}

std::pair<int, int> StartRange(Family f, double rho, int K, DelayRounding rounding) {
  switch (f) {
    case Family::kPulse:
      return {4, K - 7};
    case Family::kDelay:
      return {6, K - 1 - DelaySteps(rho, rounding)};
    case Family::kCompress:
      return {3, K - 11};
    case Family::kRotate:
      return {4, K - 9};
    case Family::kReorder:
    case Family::kShift:
    case Family::kFreeMotion:
    case Family::kPenetrate:
      return {2, K - 8};
    case Family::kBlockJump:
      return {4, K - 4};
  }
  return {0, -1};
}

OperatorDraw DrawOperator(Family f, double rho, const ProposalShape& shape, stats::Rng& rng,
                          DelayRounding rounding) {
  return DrawOperator(f, shape, StartRange(f, rho, shape.horizon, rounding), rng);
}

OperatorDraw DrawOperator(Family f, const ProposalShape& shape, std::pair<int, int> start_range,
                          stats::Rng& rng) {
  OperatorDraw d;
  const auto [lo, hi] = start_range;
  if (lo > hi) {
    throw std::invalid_argument("rho too large for family " + std::string(FamilyName(f)));
  }
  d.j = static_cast<int>(rng.UniformInt(lo, hi));
  DrawDirection(f, shape, rng, d);
  return d;
}

OperatorDraw DrawOperator(Family f, const ProposalShape& shape, const std::vector<int>& starts,
                          stats::Rng& rng) {
  if (starts.empty()) {
    throw std::invalid_argument("no start for family " + std::string(FamilyName(f)));
  }
  OperatorDraw d;
  d.j = starts[std::size_t(rng.UniformInt(0, std::int64_t(starts.size()) - 1))];
  DrawDirection(f, shape, rng, d);
  return d;
}

void ApplyOperator(Family f, double rho, const ReferenceScales& scales, const OperatorDraw& draw,
                   Window& w, DelayRounding rounding, const Eigen::RowVectorXd& state_std) {
  const auto [lo, hi] = StartRange(f, rho, w.horizon(), rounding);
  const int j = draw.j;
  if (j < lo || j > hi) {
    throw std::invalid_argument("start index " + std::to_string(j) + " outside [" +
                                std::to_string(lo) + ", " + std::to_string(hi) + "] for " +
                                std::string(FamilyName(f)));
  }
  if (f == Family::kRotate && w.z.cols() < 2) {
    throw std::invalid_argument("rotate needs at least two state coordinates");
  }
  if (EditsBlock(f) && w.z.cols() != 5) {
    throw std::invalid_argument(std::string(FamilyName(f)) +
                                " edits the T-block: it needs PushT's full state (d_z = 5)");
  }
  const Eigen::MatrixXd z = w.z;  // the original entries; every formula reads the unedited window
  const Eigen::MatrixXd a = w.a;
  switch (f) {
    case Family::kPulse:
      Pulse(rho, scales, draw, z, w);
      break;
    case Family::kDelay: {
      const int l = DelaySteps(rho, rounding);
      for (int k = j + l; k <= w.horizon(); ++k) w.z.row(k) = z.row(k - l);
      break;
    }
    case Family::kCompress:
      Compress(rho, j, z, w);
      break;
    case Family::kRotate:
      Rotate(rho, j, z, w);
      break;
    case Family::kReorder:
      for (int r = 0; r <= 5; ++r) w.a.row(j + r) = (1.0 + 0.25 * rho) * a.row(j + 5 - r);
      break;
    case Family::kShift:
      for (int r = 0; r <= 5; ++r) {
        w.a.row(j + r) = a.row(j + r) + 2.5 * rho * scales.ca[0] * draw.v.transpose();
      }
      break;
    case Family::kFreeMotion:
      FreeMotion(rho, scales, draw, z, w);
      break;
    case Family::kPenetrate:
      Penetrate(rho, scales, j, state_std, z, w);
      break;
    case Family::kBlockJump:
      for (int k = j; k <= w.horizon(); ++k) {
        w.z.row(k).segment<3>(kBlock) =
            z.row(k).segment<3>(kBlock) + rho * scales.cz[0] * draw.v.transpose();
      }
      break;
  }
}

}  // namespace pcid::eval
