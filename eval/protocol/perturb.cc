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
      return {2, K - 8};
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
  if (f == Family::kPulse || f == Family::kShift) {
    const int dims = f == Family::kPulse ? shape.state_dim : shape.command_dim;
    Eigen::VectorXd g(dims);
    for (int c = 0; c < dims; ++c) g[c] = rng.Normal();
    d.v = g / (g.norm() + 1e-8);
  }
  return d;
}

void ApplyOperator(Family f, double rho, const ReferenceScales& scales, const OperatorDraw& draw,
                   Window& w, DelayRounding rounding) {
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
  }
}

}  // namespace pcid::eval
