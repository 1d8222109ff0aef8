// The closed-loop layer on a small full-state run of the real replay (configs/pusht_block.toml with
// light fits): the nearest-chunk policy replays the demonstrator, and every stored quantity of an
// episode -- executed prefixes, deviations, labels, steps, outcome -- recomputes from its rows.
#include <gtest/gtest.h>

#include <set>
#include <sstream>

#include "db/queries.h"
#include "db/results_store.h"
#include "eval/closed_loop/episode.h"
#include "eval/config/config.h"
#include "eval/monitor/models.h"
#include "eval/physics/pusht.h"
#include "eval/runner/run_lifecycle.h"
#include "tests/common/test_util.h"
#include "tests/runner/block_config.h"

namespace pcid::eval {
namespace {

struct BlockRun {
  std::shared_ptr<const ModelSet> models;
  std::vector<Episode> train;
};

// One small block run for the whole suite.
const BlockRun& SmallBlockRun(const std::string& data_dir) {
  static const BlockRun run = [&] {
    const std::string db = testing::MakeTempDir("pcid-closed-loop") + "/r.sqlite";
    Config c = SmallBlockConfig(data_dir, db);
    for (PredictorOptions* p : {&c.ensemble, &c.history, &c.direct, &c.variable_horizon}) {
      p->samples = 256;
      p->fit.max_iterations = 20;
    }
    std::ostringstream log;
    const std::int64_t id = ExecuteRun(c, log);
    BlockRun out;
    out.models = std::make_shared<const ModelSet>(LoadModelSet(ModelPath(c, id)));
    db::Database d(db);
    std::set<std::int64_t> train;
    db::Statement st =
        d.Prepare("SELECT episode FROM episodes WHERE run_id = ? AND split = 'train'");
    st.Bind(1, id);
    while (st.Step()) train.insert(st.ColumnInt(0));
    for (const Episode& e : LoadRunData(c).episodes) {
      if (train.count(e.id)) out.train.push_back(e);
    }
    return out;
  }();
  return run;
}

TEST(NearestChunkPolicy, ReplaysTheDemonstratorFromATrainState) {
  PCID_REQUIRE_REAL_DATA(dir);
  const BlockRun& run = SmallBlockRun(dir);
  const NearestChunkPolicy policy(run.train, 32);
  EXPECT_EQ(policy.frames(), [&] {
    Eigen::Index n = 0;
    for (const Episode& e : run.train) n += e.frames();
    return n;
  }());
  int checked = 0;
  for (const Episode& e : run.train) {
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
  const BlockRun& run = SmallBlockRun(dir);
  const NearestChunkPolicy policy(run.train, 32);
  ClosedLoopOptions o;
  o.max_steps = 120;
  const ClosedLoopRunner runner(run.models, policy, o);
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
      EXPECT_EQ(a.proposals[i].scores.value, b.proposals[i].scores.value);
    }
  }
}

// A fault changes nothing before its onset and something after it.
TEST(ClosedLoop, FaultsActFromTheirOnset) {
  PCID_REQUIRE_REAL_DATA(dir);
  const BlockRun& run = SmallBlockRun(dir);
  const NearestChunkPolicy policy(run.train, 32);
  ClosedLoopOptions o;
  o.max_steps = 80;
  const ClosedLoopRunner runner(run.models, policy, o);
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

TEST(ClosedLoop, ShiftNamesRoundTripAndBadOptionsAreRefused) {
  for (ShiftKind k :
       {ShiftKind::kNone, ShiftKind::kBlockScale, ShiftKind::kMass, ShiftKind::kGainFault,
        ShiftKind::kCommandDelay, ShiftKind::kObservationNoise}) {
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
