#include "eval/protocol/perturb.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace pcid::eval {
namespace {

using stats::Rng;
constexpr int kHorizon = 32;
const ProposalShape kPushT;

Window HandWindow() {
  Window w(kPushT);
  for (int i = 0; i <= kHorizon; ++i) w.z.row(i) << 0.1 * i, 0.01 * i * i - 0.3;
  for (int i = 0; i < kHorizon; ++i) w.a.row(i) << 1.0 + 0.05 * i, -0.2 * i;
  return w;
}

ReferenceScales HandScales() {
  ReferenceScales s;
  s.cz = {0.3, 0.5, 0.7};
  s.ca = {0.4, 0.6};
  return s;
}

// Rows of `after` equal to `before` bit for bit, outside [lo, hi].
void ExpectUnchangedOutside(const auto& before, const auto& after, int lo, int hi) {
  for (Eigen::Index i = 0; i < before.rows(); ++i) {
    if (i >= lo && i <= hi) continue;
    EXPECT_EQ(before(i, 0), after(i, 0)) << "row " << i;
    EXPECT_EQ(before(i, 1), after(i, 1)) << "row " << i;
  }
}

TEST(Perturb, PulseChangesSixInteriorPositions) {
  const Window w0 = HandWindow();
  Window w = w0;
  OperatorDraw d{5, Eigen::Vector2d(0.6, 0.8)};
  ApplyOperator(Family::kPulse, 2.0, HandScales(), d, w);
  ExpectUnchangedOutside(w0.z, w.z, 6, 11);  // r = 0 (row 5) and r = 7 (row 12) unchanged
  for (int r = 1; r <= 6; ++r) {
    const double amp = 2.0 * 0.5 * std::sin(std::numbers::pi * r / 7.0);
    EXPECT_DOUBLE_EQ(w.z(5 + r, 0), w0.z(5 + r, 0) + amp * 0.6);
    EXPECT_DOUBLE_EQ(w.z(5 + r, 1), w0.z(5 + r, 1) + amp * 0.8);
    EXPECT_NE(w.z(5 + r, 0), w0.z(5 + r, 0));
  }
  EXPECT_EQ(w.a, w0.a);
}

TEST(Perturb, DelayCopiesEarlierSuffix) {
  const Window w0 = HandWindow();
  Window w = w0;
  ASSERT_EQ(DelaySteps(1.0), 2);
  ASSERT_EQ(DelaySteps(2.5), 4);  // round(3.5) = 4, half away from zero
  ASSERT_EQ(DelaySteps(0.2), 1);
  ApplyOperator(Family::kDelay, 1.0, HandScales(), {6, {}}, w);
  ExpectUnchangedOutside(w0.z, w.z, 8, 32);
  for (int k = 8; k <= 32; ++k) EXPECT_EQ(w.z.row(k), w0.z.row(k - 2)) << k;
  EXPECT_EQ(w.a, w0.a);
  EXPECT_EQ(StartRange(Family::kDelay, 1.0, kHorizon), std::make_pair(6, 29));
}

TEST(Perturb, CompressInterpolatesWithEndpointClamping) {
  const Window w0 = HandWindow();
  Window w = w0;
  ApplyOperator(Family::kCompress, 2.0, HandScales(), {3, {}}, w);  // index rate 1.7
  ExpectUnchangedOutside(w0.z, w.z, 3, 10);
  const double xi[8] = {0, 1.7, 3.4, 5.1, 6.8, 7, 7, 7};
  for (int r = 0; r <= 7; ++r) {
    const int lo = static_cast<int>(std::floor(xi[r]));
    const int hi = std::min(lo + 1, 7);
    const double wt = xi[r] - lo;
    for (int c = 0; c < 2; ++c) {
      EXPECT_NEAR(w.z(3 + r, c), (1 - wt) * w0.z(3 + lo, c) + wt * w0.z(3 + hi, c), 1e-15);
    }
  }
  // Clamped entries repeat the segment's last sample.
  EXPECT_EQ(w.z.row(8), w0.z.row(10));
  EXPECT_EQ(w.z.row(10), w0.z.row(10));
  EXPECT_EQ(w.a, w0.a);
}

TEST(Perturb, RotateIncrementsAndReconstructSuffix) {
  const Window w0 = HandWindow();
  Window w = w0;
  const double theta = 0.35;  // rho = 1
  ApplyOperator(Family::kRotate, 1.0, HandScales(), {4, {}}, w);
  ExpectUnchangedOutside(w0.z, w.z, 4, 32);
  Eigen::Matrix2d rot;
  rot << std::cos(theta), -std::sin(theta), std::sin(theta), std::cos(theta);
  Eigen::Vector2d acc = w0.z.row(3).transpose();
  for (int k = 4; k <= 11; ++k) {
    acc += rot * (w0.z.row(k) - w0.z.row(k - 1)).transpose();
    EXPECT_NEAR((w.z.row(k).transpose() - acc).norm(), 0.0, 1e-14) << k;
  }
  // Past the rotated block the original increments resume from the rotated position.
  for (int k = 12; k <= 32; ++k) {
    EXPECT_NEAR((w.z.row(k) - w.z.row(11) - (w0.z.row(k) - w0.z.row(11))).norm(), 0.0, 1e-14);
  }
  EXPECT_GT((w.z.row(32) - w0.z.row(32)).norm(), 1e-3);
  EXPECT_EQ(w.a, w0.a);
  // theta is capped at pi.
  Window w2 = w0, w3 = w0;
  ApplyOperator(Family::kRotate, 20.0, HandScales(), {4, {}}, w2);
  ApplyOperator(Family::kRotate, 9.0, HandScales(), {4, {}}, w3);  // 0.35 * 9 = 3.15 > pi
  EXPECT_EQ(w2.z, w3.z);
}

TEST(Perturb, ReorderReversesAndScalesGoals) {
  const Window w0 = HandWindow();
  Window w = w0;
  ApplyOperator(Family::kReorder, 2.0, HandScales(), {2, {}}, w);
  ExpectUnchangedOutside(w0.a, w.a, 2, 7);
  for (int r = 0; r <= 5; ++r) {
    EXPECT_EQ(w.a(2 + r, 0), 1.5 * w0.a(7 - r, 0));
    EXPECT_EQ(w.a(2 + r, 1), 1.5 * w0.a(7 - r, 1));
  }
  EXPECT_EQ(w.z, w0.z);
}

TEST(Perturb, ShiftAddsScaledDirection) {
  const Window w0 = HandWindow();
  Window w = w0;
  ApplyOperator(Family::kShift, 1.0, HandScales(), {24, Eigen::Vector2d(0.6, -0.8)}, w);
  ExpectUnchangedOutside(w0.a, w.a, 24, 29);
  for (int r = 0; r <= 5; ++r) {
    EXPECT_EQ(w.a(24 + r, 0), w0.a(24 + r, 0) + 2.5 * 1.0 * 0.4 * 0.6);
    EXPECT_EQ(w.a(24 + r, 1), w0.a(24 + r, 1) + 2.5 * 1.0 * 0.4 * -0.8);
  }
  EXPECT_EQ(w.z, w0.z);
}

TEST(Perturb, DrawsStayInRangeAndDirectionsAreUnit) {
  Rng rng(11);
  for (Family f : kAllFamilies) {
    if (EditsBlock(f)) continue;  // they need PushT's full state: BlockFamilies below
    for (double rho : {0.5, 2.5, 24.0}) {
      const auto [lo, hi] = StartRange(f, rho, kHorizon);
      ASSERT_LE(lo, hi);
      int seen_lo = 0, seen_hi = 0;
      for (int n = 0; n < 2000; ++n) {
        const OperatorDraw d = DrawOperator(f, rho, kPushT, rng);
        ASSERT_GE(d.j, lo);
        ASSERT_LE(d.j, hi);
        seen_lo += d.j == lo;
        seen_hi += d.j == hi;
        if (f == Family::kPulse || f == Family::kShift) {
          // v = g / (|g| + 1e-8): just under unit length.
          ASSERT_LE(d.v.norm(), 1.0);
          ASSERT_GT(d.v.norm(), 0.999);
        }
        Window w = HandWindow();
        ApplyOperator(f, rho, HandScales(), d, w);
      }
      EXPECT_GT(seen_lo, 0);
      EXPECT_GT(seen_hi, 0);
    }
  }
  Window w = HandWindow();
  EXPECT_THROW(ApplyOperator(Family::kPulse, 1.0, HandScales(), {26, {}}, w),
               std::invalid_argument);
}

// PushT's full state (pusher x, y, block x, y, angle), standardized-like numbers.
const ProposalShape kFullState{5, 2, kHorizon, 4};
Window FullStateWindow() {
  Window w(kFullState);
  for (int i = 0; i <= kHorizon; ++i) {
    w.z.row(i) << 0.1 * i, -0.3 + 0.01 * i, 1.0 - 0.02 * i, 0.5, 0.05 * i;
  }
  for (int i = 0; i < kHorizon; ++i) w.a.row(i) << 0.2 * i, -0.1 * i;
  return w;
}

TEST(Perturb, BlockFamiliesEditTheBlockOnly) {
  Rng rng(5);
  const Eigen::RowVectorXd sd = Eigen::RowVectorXd::Constant(5, 2.0);  // z_std + eps
  for (Family f : {Family::kFreeMotion, Family::kPenetrate, Family::kBlockJump}) {
    const OperatorDraw d = DrawOperator(f, 1.5, kFullState, rng);
    const Window before = FullStateWindow();
    Window w = before;
    ApplyOperator(f, 1.5, HandScales(), d, w, DelayRounding::kHalfAway, sd);
    EXPECT_EQ(w.a, before.a) << FamilyName(f);                          // commands untouched
    EXPECT_EQ(w.z.leftCols(2), before.z.leftCols(2)) << FamilyName(f);  // the pusher too
    const int last = f == Family::kBlockJump ? kHorizon : d.j + 6;
    const int first = f == Family::kBlockJump ? d.j : d.j + 1;
    ExpectUnchangedOutside(before.z, w.z, first, last);
    EXPECT_GT((w.z.row(first) - before.z.row(first)).norm(), 0.0) << FamilyName(f);
    if (f == Family::kPenetrate) {  // every edited frame: the block nearer the pusher
      for (int k = first; k <= last; ++k) {
        const double was = (before.z.row(k).head<2>() - before.z.row(k).segment<2>(2)).norm();
        const double now = (w.z.row(k).head<2>() - w.z.row(k).segment<2>(2)).norm();
        EXPECT_LT(now, was) << "frame " << k;
      }
    }
    if (f == Family::kBlockJump) {  // the jump is held to the end
      EXPECT_TRUE((w.z.row(kHorizon) - before.z.row(kHorizon))
                      .isApprox(w.z.row(first) - before.z.row(first)));
    }
    Window planar = HandWindow();
    EXPECT_THROW(ApplyOperator(f, 1.5, HandScales(), d, planar, DelayRounding::kHalfAway, sd),
                 std::invalid_argument);
  }
}

TEST(Perturb, ContactFamiliesStartWhereTheContactIsWhatTheyNeed) {
  std::vector<bool> contact(kHorizon, false);
  for (int t = 10; t <= 20; ++t) contact[std::size_t(t)] = true;  // touching over 10..20
  const std::pair<int, int> range = StartRange(Family::kPenetrate, 1.0, kHorizon);
  const std::vector<int> every = StartsWithContact(range, ContactNeed::kEvery, contact);
  EXPECT_EQ(every, (std::vector<int>{10, 11, 12, 13, 14}));  // j..j+6 inside 10..20
  for (int j : StartsWithContact(range, ContactNeed::kNone, contact)) {
    EXPECT_TRUE(j + 6 < 10 || j > 20) << j;
  }
  EXPECT_EQ(StartsWithContact(range, ContactNeed::kNone, contact).front(), range.first);
  EXPECT_EQ(NeedsContact(Family::kFreeMotion), ContactNeed::kNone);
  EXPECT_EQ(NeedsContact(Family::kPulse), ContactNeed::kAny);
  Rng rng(3);
  EXPECT_EQ(DrawOperator(Family::kPenetrate, kFullState, std::vector<int>{12}, rng).j, 12);
  EXPECT_THROW(DrawOperator(Family::kPenetrate, kFullState, std::vector<int>{}, rng),
               std::invalid_argument);
}

TEST(Perturb, FamilyNamesRoundTrip) {
  for (Family f : kAllFamilies) EXPECT_EQ(ParseFamily(FamilyName(f)), f);
  EXPECT_FALSE(ParseFamily("jitter").has_value());
  EXPECT_TRUE(EditsCommands(Family::kShift));
  EXPECT_FALSE(EditsCommands(Family::kRotate));
}

// Another horizon keeps the paper's ranges' distance from the window's end; K = 32 is the paper's.
TEST(Perturb, StartRangesFollowTheHorizon) {
  EXPECT_EQ(StartRange(Family::kPulse, 1.0, 32), std::make_pair(4, 25));
  EXPECT_EQ(StartRange(Family::kCompress, 1.0, 32), std::make_pair(3, 21));
  EXPECT_EQ(StartRange(Family::kRotate, 1.0, 32), std::make_pair(4, 23));
  EXPECT_EQ(StartRange(Family::kReorder, 1.0, 32), std::make_pair(2, 24));
  EXPECT_EQ(StartRange(Family::kPulse, 1.0, 16), std::make_pair(4, 9));
  EXPECT_EQ(StartRange(Family::kCompress, 1.0, 16), std::make_pair(3, 5));
  EXPECT_EQ(StartRange(Family::kDelay, 1.0, 16), std::make_pair(6, 13));
  EXPECT_DOUBLE_EQ(MaxRho(32), 24.0);
  EXPECT_EQ(StartRange(Family::kDelay, MaxRho(16), 16).first,
            StartRange(Family::kDelay, MaxRho(16), 16).second);
}

TEST(Perturb, ThreeDimensionalStatesAndCommands) {
  const ProposalShape s3{3, 4, 16, 4};
  Window w0(s3);
  for (int i = 0; i <= 16; ++i) w0.z.row(i) << 0.1 * i, 0.02 * i * i, -0.3 * i;
  for (int i = 0; i < 16; ++i) w0.a.row(i) << 1.0, 0.5 * i, -0.1 * i, 2.0;
  Rng rng(5);
  const OperatorDraw pulse = DrawOperator(Family::kPulse, 1.0, s3, rng);
  EXPECT_EQ(pulse.v.size(), 3);
  const OperatorDraw shift = DrawOperator(Family::kShift, 1.0, s3, rng);
  EXPECT_EQ(shift.v.size(), 4);
  // Rotation turns the first two coordinates of each increment; the third is kept.
  Window w = w0;
  ApplyOperator(Family::kRotate, 2.0, HandScales(), {5, {}}, w);
  for (int k = 5; k <= 16; ++k) {
    EXPECT_DOUBLE_EQ(w.z(k, 2) - w.z(k - 1, 2), w0.z(k, 2) - w0.z(k - 1, 2)) << k;
  }
  const double turned = (w.z.row(6) - w.z.row(5)).head(2).norm();
  EXPECT_NEAR(turned, (w0.z.row(6) - w0.z.row(5)).head(2).norm(), 1e-12);
  EXPECT_GT((w.z.row(6) - w0.z.row(6)).norm(), 1e-3);
  // Shift moves all four command coordinates along v; states stay bit-identical.
  w = w0;
  ApplyOperator(Family::kShift, 1.0, HandScales(), shift, w);
  EXPECT_EQ(w.z, w0.z);
  EXPECT_DOUBLE_EQ(w.a(shift.j, 3) - w0.a(shift.j, 3), 2.5 * 0.4 * shift.v[3]);
  // A one-dimensional state has no plane to rotate in.
  Window w1(ProposalShape{1, 1, 16, 4});
  w1.z.setZero();
  w1.a.setZero();
  EXPECT_THROW(ApplyOperator(Family::kRotate, 1.0, HandScales(), {5, {}}, w1),
               std::invalid_argument);
}

}  // namespace
}  // namespace pcid::eval
