// The closed-loop layer: the nearest-chunk policy replays its demonstrations and their mirror
// images are ones the physics gives; episodes recompute from their rows and repeat bit for bit;
// faults act from their onset; shift names and options. On the shared block model set
// (tests/common/block_models.h). The closed-loop stages of a run: tests/runner.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "eval/closed_loop/episode.h"
#include "eval/closed_loop/policy.h"
#include "eval/closed_loop/shift.h"
#include "eval/physics/pusht.h"
#include "tests/common/block_models.h"
#include "tests/common/test_util.h"

namespace pcid::eval {
namespace {

TEST(NearestChunkPolicy, ReplaysTheDemonstratorFromATrainState) {
  PCID_REQUIRE_REAL_DATA(dir);
  const std::vector<Episode>& train = testing::BlockTrainEpisodes(dir);
  const NearestChunkPolicy policy(train, 32);
  EXPECT_EQ(policy.frames(), [&] {
    Eigen::Index n = 0;
    for (const Episode& e : train) n += e.frames();
    return n;
  }());
  int checked = 0;
  for (const Episode& e : train) {
    const Eigen::Index t = e.frames() / 2;
    const Eigen::MatrixXd chunk = policy.Propose(e.z.row(t).transpose());
    ASSERT_EQ(chunk.rows(), 32);
    for (int k = 0; k < 32; ++k) {
      const Eigen::Index s = std::min<Eigen::Index>(t + k, e.frames() - 1);
      EXPECT_NEAR((chunk.row(k) - e.a.row(s)).norm(), 0.0, 1e-9) << "episode " << e.id;
    }
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

// The mirror image across the goal's axis: (x, y) -> (512 - y, 512 - x), angle -> pi / 2 - angle,
// an involution; the physics and the coverage rule are symmetric under it.
TEST(NearestChunkPolicy, MirroredDemonstrationsAreOnesThePhysicsGives) {
  PCID_REQUIRE_REAL_DATA(dir);
  const std::vector<Episode>& train = testing::BlockTrainEpisodes(dir);
  const Episode& e = train.front();
  const Episode m = MirrorAcrossGoalAxis(e);
  for (Eigen::Index t = 0; t < e.frames(); ++t) {
    EXPECT_NEAR(m.z(t, 0), 512 - e.z(t, 1), 1e-9);
    EXPECT_NEAR(m.z(t, 3), 512 - e.z(t, 2), 1e-9);
    EXPECT_NEAR(m.z(t, 4), M_PI / 2 - e.z(t, 4), 1e-12);
    EXPECT_NEAR(m.a(t, 1), 512 - e.a(t, 0), 1e-9);
  }
  const Episode back = MirrorAcrossGoalAxis(m);
  EXPECT_LT((back.z - e.z).cwiseAbs().maxCoeff(), 1e-9);
  physics::PushTEnv a, b;
  int pushes = 0, exact = 0, windows = 0;
  for (const Episode& ep : train) {
    const Episode mirror = MirrorAcrossGoalAxis(ep);
    for (Eigen::Index t = 0; t + 8 < ep.frames(); t += 40) {
      a.Reset(ep.z.row(t).transpose());
      b.Reset(mirror.z.row(t).transpose());
      EXPECT_NEAR(a.Coverage(), b.Coverage(), 1e-6);
      for (Eigen::Index k = 0; k < 8; ++k) {
        a.Step(ep.a.row(t + k).transpose());
        b.Step(mirror.a.row(t + k).transpose());
      }
      const Eigen::VectorXd sa = a.State(), sb = b.State();
      pushes += (sa.segment<2>(2) - ep.z.row(t).segment<2>(2).transpose()).norm() > 1.0;
      EXPECT_NEAR(sb(0), 512 - sa(1), 1e-6);
      const double block = std::hypot(sb(2) - (512 - sa(3)), sb(3) - (512 - sa(2)));
      EXPECT_LT(block, 2.0);  // the contact solver is symmetric to within a pixel or so
      exact += block < 1e-3;
      ++windows;
    }
  }
  EXPECT_GT(pushes, 10);  // the check covers windows where the pusher moved the block
  EXPECT_GT(exact, 0.9 * windows);
  const NearestChunkPolicy mirrored(train, 32, true), plain(train, 32);
  EXPECT_EQ(mirrored.frames(), 2 * plain.frames());
}

// d_last and its parts from the episode's own deviations (decision_channels.h), a_var NaN for a
// policy of one chunk per decision.
void ExpectLastPredictionChannels(const ClosedLoopEpisode& e, int m) {
  const auto e_commands = [&e](Eigen::Index executed, std::size_t j) {
    const Eigen::MatrixXd& c = e.proposals[j].commands;
    return Eigen::MatrixXd(c.topRows(c.rows() - executed));
  };
  for (std::size_t j = 0; j < e.proposals.size(); ++j) {
    const WindowScores& s = e.proposals[j].scores;
    EXPECT_TRUE(std::isnan(s[ChannelId::kAVar]));
    // One chunk per decision: STAC is 0 at the first proposal, NaN after.
    EXPECT_TRUE(j == 0 ? s[ChannelId::kStacMmd] == 0.0 : std::isnan(s[ChannelId::kStacMmd]));
    const ClosedLoopProposal* last = j > 0 ? &e.proposals[j - 1] : nullptr;
    EXPECT_EQ(s[ChannelId::kDLast], last ? last->deviation : 0.0);
    EXPECT_EQ(s[ChannelId::kDLastPusher], last ? last->pusher_deviation : 0.0);
    EXPECT_LE(s[ChannelId::kDLastPusher], s[ChannelId::kDLast]);
    double sum = 0.0;
    int n = 0;
    for (std::size_t k = j + 1 > static_cast<std::size_t>(m) ? j + 1 - m : 0; k <= j; ++k, ++n) {
      sum += k > 0 ? e.proposals[k - 1].deviation : 0.0;
    }
    EXPECT_NEAR(s[ChannelId::kDLastMean], sum / n, 1e-12);
    // d_chunk: this chunk against the unexecuted rest of the last one.
    double chunk = 0.0;
    if (last) {
      const Eigen::Index e = last->executed.rows() - 1, n = last->commands.rows() - e;
      chunk = std::sqrt((e_commands(e, j) - last->commands.bottomRows(n)).squaredNorm() /
                        static_cast<double>(n));
    }
    EXPECT_NEAR(s[ChannelId::kDChunk], chunk, 1e-12);
  }
}

// Deviation and label by brute force from the stored rows.
void ExpectRecomputes(const ClosedLoopEpisode& ep, const ClosedLoopOptions& o) {
  int step = 0;
  for (const ClosedLoopProposal& p : ep.proposals) {
    EXPECT_EQ(p.step, step);
    ASSERT_EQ(p.states.rows(), 33);
    ASSERT_EQ(p.commands.rows(), 32);
    ASSERT_GE(p.executed.rows(), 2);
    ASSERT_LE(p.executed.rows(), o.n_exec + 1);
    double worst = 0;
    for (Eigen::Index k = 1; k < p.executed.rows(); ++k) {
      for (int g : {0, 2}) {
        const double dx = p.executed(k, g) - p.states(k, g);
        const double dy = p.executed(k, g + 1) - p.states(k, g + 1);
        worst = std::max(worst, std::sqrt(dx * dx + dy * dy));
      }
    }
    EXPECT_DOUBLE_EQ(p.deviation, worst);
    EXPECT_EQ(p.realised, worst <= o.tolerance);
    step += static_cast<int>(p.executed.rows()) - 1;
  }
  EXPECT_EQ(step, ep.steps);
  EXPECT_EQ(ep.success, ep.final_coverage > physics::PushTEnv::kSuccessCoverage);
  EXPECT_TRUE(ep.success || ep.steps == o.max_steps);
}

TEST(ClosedLoop, EpisodesRecomputeFromTheirRowsAndRepeatBitForBit) {
  PCID_REQUIRE_REAL_DATA(dir);
  const std::vector<Episode>& train = testing::BlockTrainEpisodes(dir);
  const NearestChunkPolicy policy(train, 32);
  ClosedLoopOptions o;
  o.max_steps = 120;
  const ClosedLoopRunner runner(testing::BlockModels(), policy, o);
  for (std::uint64_t seed : {100000u, 100001u, 100002u}) {
    const ClosedLoopEpisode a = runner.Run(Shift{}, seed);
    ExpectRecomputes(a, o);
    // Without a shift the proposal starts at the true state.
    const physics::PushTState reset = physics::ResetState(static_cast<std::uint32_t>(seed));
    EXPECT_LT((a.proposals.front().executed.row(0).transpose() - reset).norm(), 1e-6);
    for (const ClosedLoopProposal& p : a.proposals) {
      EXPECT_EQ(p.states.row(0), p.executed.row(0));
      EXPECT_TRUE(std::isfinite(p.scores[ChannelId::kDRms]));
    }
    const ClosedLoopEpisode b = runner.Run(Shift{}, seed);
    ASSERT_EQ(a.proposals.size(), b.proposals.size());
    for (std::size_t i = 0; i < a.proposals.size(); ++i) {
      EXPECT_EQ(a.proposals[i].states, b.proposals[i].states);
      EXPECT_EQ(a.proposals[i].executed, b.proposals[i].executed);
      // Bit for bit, NaN (a_var of a one-chunk policy) included.
      EXPECT_EQ(std::memcmp(a.proposals[i].scores.value.data(), b.proposals[i].scores.value.data(),
                            sizeof(double) * kNumChannels),
                0);
    }
    ExpectLastPredictionChannels(a, o.last_proposals);
  }
}

// A fault changes nothing before its onset and something after it.
TEST(ClosedLoop, FaultsActFromTheirOnset) {
  PCID_REQUIRE_REAL_DATA(dir);
  const std::vector<Episode>& train = testing::BlockTrainEpisodes(dir);
  const NearestChunkPolicy policy(train, 32);
  ClosedLoopOptions o;
  o.max_steps = 80;
  const ClosedLoopRunner runner(testing::BlockModels(), policy, o);
  const ClosedLoopEpisode none = runner.Run(Shift{}, 100003);
  for (const Shift fault :
       {Shift{ShiftKind::kGainFault, 0.3, 40}, Shift{ShiftKind::kCommandDelay, 1.0, 40}}) {
    const ClosedLoopEpisode f = runner.Run(fault, 100003);
    ExpectRecomputes(f, o);
    bool differs_after = false;
    for (std::size_t i = 0; i < std::min(none.proposals.size(), f.proposals.size()); ++i) {
      const ClosedLoopProposal& a = none.proposals[i];
      const ClosedLoopProposal& b = f.proposals[i];
      if (a.step + o.n_exec <= 40) {
        EXPECT_EQ(a.executed, b.executed) << ShiftKindToString(fault.kind) << " step " << a.step;
      } else {
        differs_after |= a.executed != b.executed;
      }
    }
    EXPECT_TRUE(differs_after) << ShiftKindToString(fault.kind);
  }
}

// Sentinel's shifts: the T's scales drawn per episode from its seed, within their bounds, the
// uniform draw isotropic, the per-axis draw within the aspect limit; the T they give has its bar
// and stem scaled as Sentinel's pusht_env.py scales them.
TEST(ClosedLoop, SentinelsBlockScalesAreDrawnPerEpisodeWithinTheirBounds) {
  const Shift uniform{ShiftKind::kBlockScaleUniform, 1.3, -1};
  const Shift xy{ShiftKind::kBlockScaleXY, 2.0, -1};
  double lowest = 2, highest = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const BlockScales u = DrawBlockScales(uniform, seed);
    EXPECT_EQ(u.x, u.y);
    EXPECT_GE(u.x, 1.0);
    EXPECT_LE(u.x, 1.3);
    const BlockScales s = DrawBlockScales(xy, seed);
    EXPECT_LT(std::max(s.x, s.y) / std::min(s.x, s.y), kSentinelAspectLimit);
    for (double v : {s.x, s.y}) {
      EXPECT_GE(v, 1.0);
      EXPECT_LE(v, 2.0);
      lowest = std::min(lowest, v);
      highest = std::max(highest, v);
    }
    EXPECT_EQ(DrawBlockScales(xy, seed).x, s.x);  // the episode's seed decides
  }
  EXPECT_LT(lowest, 1.1);  // the draws cover their range
  EXPECT_GT(highest, 1.8);
  EXPECT_NE(DrawBlockScales(xy, 1).x, DrawBlockScales(xy, 2).x);
  EXPECT_EQ(DrawBlockScales(Shift{ShiftKind::kBlockScale, 1.5, -1}, 0).x, 1.5);
  EXPECT_EQ(DrawBlockScales(Shift{ShiftKind::kMass, 3.0, -1}, 0).x, 1.0);
  // The bar's length scales by x (4 * 30 * x wide), its thickness by y (30 * y).
  physics::PushTOptions o;
  o.block_scale_x = 1.5;
  o.block_scale_y = 1.2;
  physics::PushTEnv env(o);
  env.Reset(0);
  const physics::Quad bar = env.BlockPolygons()[0];
  const double length = (bar.row(0) - bar.row(1)).norm(),
               thickness = (bar.row(1) - bar.row(2)).norm();
  EXPECT_NEAR(length, 4 * 30 * 1.5, 1e-9);
  EXPECT_NEAR(thickness, 30 * 1.2, 1e-9);
}

TEST(ClosedLoop, ShiftNamesRoundTripAndBadOptionsAreRefused) {
  for (ShiftKind k : {ShiftKind::kNone, ShiftKind::kBlockScale, ShiftKind::kMass,
                      ShiftKind::kGainFault, ShiftKind::kCommandDelay, ShiftKind::kObservationNoise,
                      ShiftKind::kBlockScaleUniform, ShiftKind::kBlockScaleXY}) {
    ShiftKind back = ShiftKind::kNone;
    ASSERT_TRUE(StringToShiftKind(ShiftKindToString(k), &back));
    EXPECT_EQ(back, k);
  }
  ShiftKind k;
  EXPECT_FALSE(StringToShiftKind("wind", &k));
  std::string error;
  ClosedLoopOptions o;
  o.n_exec = 0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("n_exec"), std::string::npos);
}

}  // namespace
}  // namespace pcid::eval
