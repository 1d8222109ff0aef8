// The flow-matching chunk policy (eval/closed_loop/flow_policy.h) without a fit: its features, its
// training pairs (and their mirror images), the standardization, and decisions that repeat bit
// for bit for the same observation and last goal, whatever thread makes them, with sample 0 the
// chunk it proposes. Its fit: tests/protocol/policy_training_test.cc.
#include "eval/closed_loop/flow_policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "eval/closed_loop/decision_channels.h"
#include "stats/random.h"

namespace pcid::eval {
namespace {

Episode Straight(std::int64_t id, int frames) {
  Episode e;
  e.id = id;
  e.z.resize(frames, 5);
  e.a.resize(frames, 2);
  for (int t = 0; t < frames; ++t) {
    e.z.row(t) << 100.0 + 3.0 * t, 200.0, 300.0, 250.0 + t, 0.01 * t;
    e.a.row(t) << 110.0 + 3.0 * t, 200.0;
  }
  return e;
}

// A model with random weights: decisions are arbitrary but must be exactly reproducible.
FlowPolicyModel RandomModel(int chunk, bool joint = false) {
  FlowPolicyModel m;
  m.chunk = chunk;
  m.joint = joint;
  m.samples = 4;
  m.seed = 17;
  const predictors::FlowShape shape = m.shape();
  m.net.mlp = predictors::Mlp(predictors::MlpArchitecture{
      shape.Inputs(), {16}, shape.dims, predictors::Activation::kSilu, true});
  stats::Rng rng(5);
  m.net.theta.resize(static_cast<std::size_t>(m.net.mlp.num_parameters()));
  for (double& v : m.net.theta) v = 0.2 * rng.Normal();
  m.condition_mean = Eigen::VectorXd::Zero(kFlowPolicyConditions);
  m.condition_scale = Eigen::VectorXd::Constant(kFlowPolicyConditions, 100.0);
  m.sample_mean = Eigen::VectorXd::Zero(m.SampleDims());
  m.sample_scale = Eigen::VectorXd::Constant(m.SampleDims(), 10.0);
  return m;
}

TEST(FlowChunkPolicy, FeaturesPutThePusherInTheBlockFrame) {
  Eigen::VectorXd o(5);
  o << 110.0, 200.0, 100.0, 200.0, M_PI / 2;  // pusher 10 px along world x from the block
  const Eigen::VectorXd f = FlowPolicyFeatures(o, Eigen::Vector2d(113.0, 196.0));
  ASSERT_EQ(f.size(), kFlowPolicyConditions);
  EXPECT_NEAR(f(4), 0.0, 1e-15);  // cos theta
  EXPECT_NEAR(f(5), 1.0, 1e-15);  // sin theta
  EXPECT_NEAR(f(6), 0.0, 1e-12);  // world x is the block's -y when it is turned by pi / 2
  EXPECT_NEAR(f(7), -10.0, 1e-12);
  EXPECT_EQ(f(8), 3.0);  // the last goal relative to the pusher
  EXPECT_EQ(f(9), -4.0);
}

TEST(FlowChunkPolicy, TrainingPairsAreTheDemonstratorsChunks) {
  const std::vector<Episode> train = {Straight(0, 12), Straight(1, 7)};
  const FlowPolicyData d = FlowPolicyTrainingData(train, 4, false);
  ASSERT_EQ(d.conditions.cols(), 19);
  ASSERT_EQ(d.samples.rows(), 8);
  // Frame 2 of episode 0: goals a_2 .. a_5 relative to p_2, the last goal a_1.
  for (int k = 0; k < 4; ++k) {
    EXPECT_DOUBLE_EQ(d.samples(2 * k, 2), 10.0 + 3.0 * k);
    EXPECT_DOUBLE_EQ(d.samples(2 * k + 1, 2), 0.0);
  }
  EXPECT_DOUBLE_EQ(d.conditions(8, 2), 7.0);  // a_1 - p_2 = 113 - 106
  EXPECT_DOUBLE_EQ(d.conditions(8, 0), 0.0);  // no last goal at t = 0: the pusher itself
  // Past the end the episode's last command is held: frame 5 of episode 1 (7 frames).
  EXPECT_DOUBLE_EQ(d.samples(6, 12 + 5), 110.0 + 18.0 - (100.0 + 15.0));
  EXPECT_EQ(FlowPolicyTrainingData(train, 4, true).conditions.cols(), 38);
  EXPECT_THROW(FlowPolicyTrainingData(train, 0, false), std::invalid_argument);
}

TEST(FlowChunkPolicy, StandardizedDataHaveZeroMeanAndUnitScale) {
  const std::vector<Episode> train = {Straight(0, 40), Straight(1, 25)};
  FlowPolicyModel m = RandomModel(4);
  const FlowPolicyData d = StandardizeFlowPolicyData(FlowPolicyTrainingData(train, 4, true), m);
  EXPECT_LT(d.samples.rowwise().mean().cwiseAbs().maxCoeff(), 1e-12);
  for (Eigen::Index r = 0; r < d.conditions.rows(); ++r) {
    const double var = d.conditions.row(r).squaredNorm() / static_cast<double>(d.conditions.cols());
    // A constant feature keeps its floor scale and stays at zero.
    if (m.condition_scale(r) > 1e-3 * m.condition_scale.maxCoeff()) {
      EXPECT_NEAR(var, 1.0, 1e-9) << "feature " << r;
    }
  }
}

TEST(FlowChunkPolicy, DecisionsRepeatOnAnyThreadAndProposeSampleZero) {
  const FlowChunkPolicy policy(RandomModel(6));
  Eigen::MatrixXd history(2, 5);
  history << 100, 100, 250, 250, 0.3, 120, 110, 250, 251, 0.31;
  const Eigen::Vector2d g(125.0, 112.0);
  const std::vector<Eigen::MatrixXd> a = policy.SampleChunks(history.row(1).transpose(), g, 4);
  std::vector<Eigen::MatrixXd> b;
  std::thread([&] { b = policy.SampleChunks(history.row(1).transpose(), g, 4); }).join();
  ASSERT_EQ(a.size(), 4u);
  for (std::size_t j = 0; j < a.size(); ++j) {
    ASSERT_EQ(a[j].rows(), 6);
    EXPECT_EQ(a[j], b[j]);
  }
  EXPECT_NE(a[0], a[1]);  // different noise per sample
  const PolicyProposal p = policy.ProposeAfter(history, g);
  EXPECT_EQ(p.commands, a[0]);
  EXPECT_FALSE(p.states.has_value());
  // Another last goal is another decision.
  EXPECT_NE(policy.ProposeAfter(history, Eigen::Vector2d(90.0, 90.0)).commands, a[0]);
  // Without a last goal, the pusher stands in for it.
  EXPECT_EQ(
      policy.ProposeChunk(history).commands,
      policy.SampleChunks(history.row(1).transpose(), history.row(1).head<2>().transpose(), 1)[0]);
}

TEST(FlowChunkPolicy, ChunkBasisIsOrthonormalAndRoundTrips) {
  const Eigen::MatrixXd q = ChunkBasis(32, 32);
  EXPECT_LT((q.transpose() * q - Eigen::MatrixXd::Identity(32, 32)).cwiseAbs().maxCoeff(), 1e-12);
  FlowPolicyModel m = RandomModel(32);
  m.coefficients = 32;  // a complete basis: decoding undoes encoding
  const Eigen::MatrixXd offsets = Eigen::MatrixXd::Random(64, 3);
  const Eigen::MatrixXd enc = EncodeChunks(m, offsets);
  ASSERT_EQ(enc.rows(), 64);
  const Eigen::MatrixXd back = DecodeChunk(m, enc.col(1));
  for (int k = 0; k < 32; ++k) {
    EXPECT_NEAR(back(k, 0), offsets(2 * k, 1), 1e-12);
    EXPECT_NEAR(back(k, 1), offsets(2 * k + 1, 1), 1e-12);
  }
  // A straight ramp is nearly all in the first coefficients; a few reconstruct it closely.
  m.coefficients = 6;
  Eigen::MatrixXd ramp(64, 1);
  for (int k = 0; k < 32; ++k) ramp.col(0).segment(2 * k, 2) << 3.0 * k, -1.0 * k;
  const Eigen::MatrixXd r = DecodeChunk(m, EncodeChunks(m, ramp).col(0));
  double worst = 0;
  for (int k = 0; k < 32; ++k) worst = std::max(worst, std::abs(r(k, 0) - 3.0 * k));
  EXPECT_LT(worst, 5.0);   // of a 93 px ramp
  EXPECT_GT(worst, 1e-6);  // but not exactly: 6 of 32 functions
  EXPECT_THROW(ChunkBasis(8, 9), std::invalid_argument);
}

TEST(FlowChunkPolicy, ModelFileRoundTripsExactly) {
  FlowPolicyModel m = RandomModel(6);
  m.coefficients = 3;
  m.noise_scale = 0.7;
  m.sample_mean = Eigen::VectorXd::Random(6);
  m.sample_scale = Eigen::VectorXd::Constant(6, 4.0);
  m.net.mlp = predictors::Mlp(predictors::MlpArchitecture{
      m.shape().Inputs(), {5}, m.SampleDims(), predictors::Activation::kTanh, true});
  m.net.theta.assign(static_cast<std::size_t>(m.net.mlp.num_parameters()), 0.0);
  for (std::size_t i = 0; i < m.net.theta.size(); ++i) m.net.theta[i] = std::sin(1e3 * i) / 3.0;
  const FlowPolicyModel back = ParseFlowPolicyJson(FlowPolicyJson(m), "test");
  EXPECT_EQ(back.net.theta, m.net.theta);
  EXPECT_EQ(back.sample_mean, m.sample_mean);
  EXPECT_EQ(back.noise_scale, 0.7);
  EXPECT_EQ(back.coefficients, 3);
  Eigen::VectorXd o(5);
  o << 200, 210, 250, 260, 1.0;
  EXPECT_EQ(FlowChunkPolicy(back).SampleChunks(o, Eigen::Vector2d(205, 215), 2),
            FlowChunkPolicy(m).SampleChunks(o, Eigen::Vector2d(205, 215), 2));
  std::string text = FlowPolicyJson(m);
  text.replace(text.find("\"coefficients\":3"), 16, "\"coefficients\":4");  // 8 sample dims
  EXPECT_THROW(ParseFlowPolicyJson(text, "test"), std::invalid_argument);
  EXPECT_THROW(ParseFlowPolicyJson("{", "test"), std::invalid_argument);
}

TEST(FlowChunkPolicy, RefusesAModelThatDoesNotMatchItsChunk) {
  FlowPolicyModel m = RandomModel(6);
  m.chunk = 5;
  EXPECT_THROW(FlowChunkPolicy{m}, std::invalid_argument);
  m = RandomModel(6);
  m.sample_scale(3) = 0.0;
  EXPECT_THROW(FlowChunkPolicy{m}, std::invalid_argument);
  m = RandomModel(6);
  m.net.theta.pop_back();
  EXPECT_THROW(FlowChunkPolicy{m}, std::invalid_argument);
}

// Joint mode: a training sample carries the states after the frame (offsets from it, the angle's
// summed over wrapped steps), and a proposal carries the policy's own states, row 0 the
// observation; the model file keeps the mode.
TEST(FlowChunkPolicy, JointModeSamplesTheStatesAfterTheGoals) {
  Episode e = Straight(0, 10);
  e.z(9, 4) = 0.09 + 2 * M_PI;  // a wrapped angle column: the offset stays 0.01 per step
  const FlowPolicyData d = FlowPolicyTrainingData({e}, 4, false, /*joint=*/true);
  ASSERT_EQ(d.samples.rows(), 4 * kFlowJointCoordinates);
  for (int k = 0; k < 4; ++k) {
    const Eigen::VectorXd x = d.samples.col(2).segment(kFlowJointCoordinates * k, 7);
    EXPECT_EQ(x(0), 10.0 + 3.0 * k);  // goal k - pusher at t = 2
    EXPECT_EQ(x(1), 0.0);
    EXPECT_EQ(x(2), 3.0 * (k + 1));            // the pusher of state 2 + k + 1
    EXPECT_EQ(x(5), k + 1.0);                  // the block's y
    EXPECT_NEAR(x(6), 0.01 * (k + 1), 1e-12);  // the angle
  }
  const Eigen::VectorXd end = d.samples.col(8).segment(kFlowJointCoordinates * 3, 7);
  EXPECT_NEAR(end(6), 0.01, 1e-12);  // past the episode's end, its last state
  EXPECT_EQ(end(2), 3.0);

  FlowPolicyModel m = RandomModel(6, /*joint=*/true);
  EXPECT_EQ(m.SampleDims(), 6 * kFlowJointCoordinates);
  const FlowChunkPolicy policy(m);
  EXPECT_EQ(policy.Name(), "flow_matching_joint");
  Eigen::MatrixXd history(1, 5);
  history << 120, 110, 250, 251, 0.31;
  const PolicyProposal p = policy.ProposeAfter(history, Eigen::Vector2d(125.0, 112.0));
  ASSERT_TRUE(p.states.has_value());
  ASSERT_EQ(p.states->rows(), 7);
  EXPECT_EQ(p.states->row(0), history.row(0));
  const FlowDecision decision =
      policy.Sample(history.row(0).transpose(), Eigen::Vector2d(125.0, 112.0), m.samples);
  EXPECT_EQ(*p.states, decision.states[0]);
  EXPECT_EQ(p.commands, decision.commands[0]);
  // Decoding undoes encoding for every coordinate with a complete basis.
  m.coefficients = 6;
  const Eigen::MatrixXd raw = Eigen::MatrixXd::Random(6 * kFlowJointCoordinates, 2);
  const Eigen::MatrixXd back = DecodeChunk(m, EncodeChunks(m, raw).col(1));
  for (int k = 0; k < 6; ++k) {
    for (int c = 0; c < kFlowJointCoordinates; ++c) {
      EXPECT_NEAR(back(k, c), raw(kFlowJointCoordinates * k + c, 1), 1e-12);
    }
  }
  const FlowPolicyModel file = ParseFlowPolicyJson(FlowPolicyJson(RandomModel(6, true)), "t");
  EXPECT_TRUE(file.joint);
  EXPECT_FALSE(ParseFlowPolicyJson(FlowPolicyJson(RandomModel(6)), "t").joint);
}

// N samples per decision reach the closed loop with sample 0 executed; a_var is their variance.
TEST(FlowChunkPolicy, SamplesReachTheProposalAndGiveTheirVariance) {
  const FlowChunkPolicy policy(RandomModel(6));  // 4 samples
  Eigen::MatrixXd history(1, 5);
  history << 120, 110, 250, 251, 0.31;
  const PolicyProposal p = policy.ProposeAfter(history, Eigen::Vector2d(125.0, 112.0));
  ASSERT_EQ(p.samples.size(), 4u);
  EXPECT_EQ(p.samples[0], p.commands);
  Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(6, 2);
  for (const Eigen::MatrixXd& s : p.samples) mean += s / 4.0;
  double sum = 0;
  for (const Eigen::MatrixXd& s : p.samples) {
    for (int k = 0; k < 6; ++k) sum += (s.row(k) - mean.row(k)).squaredNorm();
  }
  EXPECT_NEAR(ActionSampleVariance(p.samples), sum / 3.0 / 6.0, 1e-9 * sum);
  EXPECT_GT(ActionSampleVariance(p.samples), 0.0);
  EXPECT_TRUE(std::isnan(ActionSampleVariance({p.commands})));
  EXPECT_THROW(ActionSampleVariance({p.commands, Eigen::MatrixXd::Zero(5, 2)}),
               std::invalid_argument);
  // STAC: the same distribution over the shared steps gives 0, a moved one more; d_chunk is the
  // RMS gap of the executed chunks over those steps.
  ExecutedPredictions before;
  before.last_commands = p.commands;
  before.last_executed = 2;
  before.last_samples = p.samples;
  std::vector<Eigen::MatrixXd> same, moved;
  for (const Eigen::MatrixXd& s : p.samples) {
    Eigen::MatrixXd next = Eigen::MatrixXd::Zero(6, 2);
    next.topRows(4) = s.bottomRows(4);
    same.push_back(next);
    next.col(0).array() += 40.0;
    moved.push_back(next);
  }
  EXPECT_NEAR(StacMmd(same, before), 0.0, 1e-12);
  EXPECT_GT(StacMmd(moved, before), 0.1);
  EXPECT_NEAR(ChunkDiscrepancy(moved[0], before), 40.0, 1e-9);
  EXPECT_TRUE(std::isnan(StacMmd({moved[0]}, before)));
  EXPECT_EQ(StacMmd(moved, ExecutedPredictions{}), 0.0);  // the first proposal
}

}  // namespace
}  // namespace pcid::eval
