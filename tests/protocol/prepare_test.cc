// The fits of the data preparation on hand-made episodes: the empirical reference scales and the
// standardizer, each from the train episodes only.
#include "eval/protocol/prepare.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pcid::eval {
namespace {

TEST(Empirical, ReferenceScalesAreMarginTimesQuantilePlusEpsilon) {
  Episode e;
  e.z.resize(4, 2);
  e.z << 0, 0, 3, 4, 3, 4, 3, 4;  // first-difference norms {5, 0, 0}
  e.a.resize(4, 2);
  e.a << 0, 0, 0, 1, 0, 3, 0, 3;  // first-difference norms {1, 2, 0}
  const Episode* train[] = {&e};
  ScaleOptions o;
  CompatOptions all_frames;
  all_frames.command_frames = CommandFrames::kAllFrames;
  const ReferenceScales s = FitReferenceScales(train, o, all_frames);
  EXPECT_DOUBLE_EQ(s.cz[0], 1.25 * (0 + 0.99 * 5) + 1e-6);  // h = 0.995 * 2 = 1.99
  EXPECT_DOUBLE_EQ(s.ca[0], 1.25 * (1 + 0.99 * 1) + 1e-6);
  EXPECT_DOUBLE_EQ(s.eta, 0.1 * s.cz[0]);
}

TEST(Standardizer, PopulationStdOfTrainFrames) {
  Episode e1, e2;
  e1.z.resize(2, 2);
  e1.z << 0, 10, 2, 10;
  e1.a = e1.z;
  e2.z.resize(2, 2);
  e2.z << 4, 10, 6, 10;
  e2.a = e2.z;
  const Episode* train[] = {&e1, &e2};
  const Standardizer s = FitStandardizer(train, 1e-6, CompatOptions{});
  EXPECT_DOUBLE_EQ(s.z_mean[0], 3.0);
  EXPECT_DOUBLE_EQ(s.z_std[0], std::sqrt(5.0));  // population: (9 + 1 + 1 + 9) / 4
  EXPECT_DOUBLE_EQ(s.z_std[1], 0.0);
  const Eigen::MatrixXd t = s.StandardizeStates(e2.z);
  EXPECT_DOUBLE_EQ(t(0, 0), 1.0 / (std::sqrt(5.0) + 1e-6));
  EXPECT_DOUBLE_EQ(t(0, 1), 0.0);  // constant coordinate: divided by eps, centred at 0
}

}  // namespace
}  // namespace pcid::eval
