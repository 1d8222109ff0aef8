#include "eval/monitor/empirical.h"

#include <gtest/gtest.h>

#include "eval/data/dataset.h"
#include "stats/random.h"

namespace pcid::eval {
namespace {

using stats::Rng;
constexpr int kHorizon = 32;

Window PushTWindow() { return Window(ProposalShape{}); }

TEST(Empirical, ScoresOfAHandWindow) {
  Window w = PushTWindow();
  w.z.setZero();
  w.a.setZero();
  w.z(10, 0) = 3.0;  // one spike: Delta^1 max 3, Delta^2 max 6, Delta^3 max 9 (norms)
  w.a(5, 1) = 2.0;   // Delta^1 max 2, Delta^2 max 4
  ReferenceScales s;
  s.cz = {1.5, 2.0, 3.0};
  s.ca = {0.5, 1.0};
  s.eta = 0.15;
  const EmpiricalScores e = ComputeEmpiricalScores(w, s);
  EXPECT_DOUBLE_EQ(e.rz[0], 2.0);
  EXPECT_DOUBLE_EQ(e.rz[1], 3.0);
  EXPECT_DOUBLE_EQ(e.rz[2], 3.0);
  EXPECT_DOUBLE_EQ(e.ra[0], 4.0);
  EXPECT_DOUBLE_EQ(e.ra[1], 4.0);
  EXPECT_DOUBLE_EQ(e.r_state, 3.0);
  EXPECT_DOUBLE_EQ(e.r_cmd, 4.0);
  EXPECT_DOUBLE_EQ(e.r_pair, 3.0 / (1.5 + 0.15));
}

TEST(Empirical, DifferenceNormsUseBinomialWeights) {
  Trajectory x(5, 2);
  x << 0, 0, 1, 0, 4, 0, 9, 0, 16, 0;  // squares: second difference 2, third 0
  std::vector<double> v;
  AppendDifferenceNorms(x, 2, v);
  EXPECT_EQ(v, (std::vector<double>{2, 2, 2}));
  v.clear();
  AppendDifferenceNorms(x, 3, v);
  EXPECT_EQ(v, (std::vector<double>{0, 0}));
}

// Appendix B: r_pair <= r^z_1 for every window, so max{r^z_1, r_pair} = r^z_1.
TEST(Empirical, PairRatioNeverExceedsOneStepScore) {
  Rng rng(3);
  for (int trial = 0; trial < 5000; ++trial) {
    Window w = PushTWindow();
    const double step = 0.01 + rng.Uniform();
    w.z.row(0) << rng.Normal(), rng.Normal();
    for (int i = 1; i <= kHorizon; ++i) {
      // Mix of smooth drifts, straight lines (the tight case) and jumps.
      const double kind = rng.Uniform();
      Eigen::RowVector2d d(rng.Normal(), rng.Normal());
      if (kind < 0.3) d = Eigen::RowVector2d(step, 0.0);
      if (kind > 0.95) d *= 20.0;
      w.z.row(i) = w.z.row(i - 1) + d;
    }
    w.a.setZero();
    ReferenceScales s;
    s.cz = {0.05 + rng.Uniform(), 1.0, 1.0};
    s.eta = (trial % 2 ? 0.1 : 0.0) * s.cz[0];
    const EmpiricalScores e = ComputeEmpiricalScores(w, s);
    ASSERT_LE(e.r_pair, e.rz[0]) << "trial " << trial;
    ASSERT_EQ(std::max(e.rz[0], e.r_pair), e.rz[0]);
  }
}

// Any dimension: a 3-D window's differences are 3-vector norms, and a d = 2 window embedded in
// d = 3 with a zero third coordinate scores exactly as the 2-D window does.
TEST(Empirical, ThreeDimensionalWindowsScoreTheirNorms) {
  Rng rng(11);
  const ProposalShape s3{3, 3, 32, 4};
  Window w2 = PushTWindow(), w3(s3);
  for (int i = 0; i <= kHorizon; ++i) {
    w2.z.row(i) << rng.Normal(), rng.Normal();
    w3.z.row(i) << w2.z(i, 0), w2.z(i, 1), 0.0;
  }
  for (int i = 0; i < kHorizon; ++i) {
    w2.a.row(i) << rng.Normal(), rng.Normal();
    w3.a.row(i) << w2.a(i, 0), w2.a(i, 1), 0.0;
  }
  ReferenceScales sc;
  sc.cz = {0.5, 0.7, 0.9};
  sc.ca = {0.4, 0.6};
  const EmpiricalScores e2 = ComputeEmpiricalScores(w2, sc), e3 = ComputeEmpiricalScores(w3, sc);
  EXPECT_EQ(e2.rz, e3.rz);
  EXPECT_EQ(e2.ra, e3.ra);
  EXPECT_EQ(e2.r_pair, e3.r_pair);
  w3.z(10, 2) = 4.0;  // a spike in the third coordinate only
  EXPECT_DOUBLE_EQ(ComputeEmpiricalScores(w3, sc).rz[0] * sc.cz[0],
                   std::max(4.0, (w3.z.row(10) - w3.z.row(9)).norm()));
}

}  // namespace
}  // namespace pcid::eval
