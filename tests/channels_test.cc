#include "eval/channels.h"

#include <gtest/gtest.h>

#include <cmath>

#include "eval/monitor.h"
#include "eval/protocol.h"

namespace pcid::eval {
namespace {

// A member that ignores its input: f_m(z, a) = c_m.
NetModel ConstantMember(double cx, double cy) {
  predictors::MlpArchitecture arch{4, {}, 2, predictors::Activation::kTanh, false};
  NetModel n{predictors::Mlp(arch), std::vector<double>(10, 0.0)};
  n.theta[8] = cx;  // b_L follows the 2 x 4 weight matrix
  n.theta[9] = cy;
  return n;
}

ModelSet HandModels() {
  ModelSet m;
  m.ensemble = {ConstantMember(0, 0), ConstantMember(0.3, 0), ConstantMember(0, 0.6)};
  m.lambda = 0.03;
  m.c_sr = 2.0;
  m.trigger_score = "d_rms";
  m.tau = 0.25;
  return m;
}

TEST(ChannelScorer, EnsembleStatisticsOnAHandComputedCase) {
  const ModelSet m = HandModels();
  Window w;
  w.a.setZero();
  w.z.row(0) << 1.0, -1.0;
  for (int i = 0; i < kHorizon; ++i) {
    const Eigen::RowVector2d step =
        i == 5 ? Eigen::RowVector2d(0.5, 0.2) : Eigen::RowVector2d(0.1, 0.2);
    w.z.row(i + 1) = w.z.row(i) + step;
  }
  ChannelScorer scorer(m);
  const WindowScores s = scorer.Score(w);
  // mu_i = z_i + (0.1, 0.2); sigma = (sqrt(0.03), sqrt(0.12)) with the M - 1 divisor.
  const double sx = std::sqrt(0.03), sy = std::sqrt(0.12);
  EXPECT_NEAR(s.u, std::sqrt((0.03 + 0.12) / 2), 1e-12);
  // Only transition 5 departs from mu, by (0.4, 0).
  EXPECT_NEAR(s.d_rms, std::sqrt(0.16 / 2), 1e-12);
  const double e_sr = std::sqrt(std::pow(0.4 / (sx + 0.03), 2) / 2);
  EXPECT_NEAR(s.max_e_sr, e_sr, 1e-12);
  EXPECT_NEAR(s.r_spread, e_sr / 2.0, 1e-12);
  EXPECT_NEAR(scorer.e_sr()[4], 0.0, 1e-12);
  EXPECT_NEAR(scorer.e_sr()[5], e_sr, 1e-12);
  EXPECT_EQ(s.d_max, std::max({s.empirical.r_state, s.empirical.r_cmd, s.r_spread}));
  EXPECT_EQ(s.trigger, 1.0);  // d_rms = 0.283 > tau = 0.25
  (void)sy;
}

TEST(ChannelScorer, PlantResidualVanishesOnPlantTrajectoriesOnly) {
  ModelSet m = HandModels();
  m.standardizer.z_mean << 250, 240;
  m.standardizer.z_std << 90, 110;
  m.standardizer.a_mean << 251, 239;
  m.standardizer.a_std << 95, 105;
  // A raw trajectory of the plant, standardized with different position and goal statistics.
  Proposal raw;
  Eigen::Vector2d x(200, 300), v(30, -20);
  for (int i = 0; i <= kHorizon; ++i) {
    raw.states.row(i) = x.transpose();
    if (i == kHorizon) break;
    const Eigen::Vector2d goal(200 + 5.0 * i, 300 - 3.0 * i * (i % 3));
    raw.commands.row(i) = goal.transpose();
    predictors::PdPlantStep<double>(100.0, 20.0, {}, goal, x, v);
  }
  Monitor monitor(m);
  EXPECT_LT(monitor.Score(raw).scores.d_plant, 1e-12);
  Proposal edited = raw;
  edited.states(20, 0) += 1.0;  // one pixel
  const double d = monitor.Score(edited).scores.d_plant;
  EXPECT_GT(d, 1e-3);
}

TEST(Trigger, ThresholdIndexForSeveralB) {
  EXPECT_EQ(ThresholdIndex(600, 0.95), 571);  // the paper's 571st ordered score
  EXPECT_EQ(ThresholdIndex(1, 0.95), 1);
  EXPECT_EQ(ThresholdIndex(2, 0.95), 2);
  EXPECT_EQ(ThresholdIndex(21, 0.95), 20);    // 0.95 * 20 = 19 exactly
  EXPECT_EQ(ThresholdIndex(100, 0.95), 96);   // ceil(94.05) = 95
  EXPECT_EQ(ThresholdIndex(101, 0.95), 96);   // 0.95 * 100 = 95 exactly
  EXPECT_EQ(ThresholdIndex(1000, 0.9), 901);  // ceil(899.1) = 900
}

TEST(Monitor, ParsesProposalLinesAndReportsErrors) {
  std::string line;
  for (int i = 0; i < 130; ++i) {
    if (i) line += ',';
    line += std::to_string(i);
  }
  Proposal p;
  EXPECT_FALSE(ParseProposalLine(line, p).has_value());
  EXPECT_EQ(p.states(32, 1), 65);
  EXPECT_EQ(p.commands(0, 0), 66);
  EXPECT_EQ(p.commands(31, 1), 129);
  EXPECT_NE(ParseProposalLine(line + ",1", p)->find("got 131"), std::string::npos);
  EXPECT_NE(ParseProposalLine("1,2", p)->find("expected 130"), std::string::npos);
  EXPECT_NE(ParseProposalLine(line.substr(0, line.size() - 3) + "x", p)->find("not a number"),
            std::string::npos);
  std::string with_nan = line;
  with_nan.replace(0, 1, "nan");
  EXPECT_NE(ParseProposalLine(with_nan, p)->find("not finite"), std::string::npos);
}

}  // namespace
}  // namespace pcid::eval
