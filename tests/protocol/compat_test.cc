// The paper-compatibility switches ([compat]): each default follows the paper's text, and each
// alternative reading changes exactly what it says on hand-built data.
#include <gtest/gtest.h>

#include "eval/data/simulator.h"
#include "eval/protocol/options.h"
#include "eval/protocol/perturb.h"
#include "eval/protocol/prepare.h"

namespace pcid::eval {
namespace {

// Two 4-frame episodes, 1-D motion along x; commands equal states except a last-frame goal far
// away (which only "all_frames" lets in).
std::vector<Episode> TwoEpisodes() {
  std::vector<Episode> out(2);
  for (int e = 0; e < 2; ++e) {
    out[e].id = e;
    out[e].z.resize(4, 2);
    for (int i = 0; i < 4; ++i) out[e].z.row(i) << 10.0 * e + i, 0.0;
    out[e].a = out[e].z;
    out[e].a(3, 0) = 100.0;
  }
  return out;
}

double Scale(double q_lin) { return 1.25 * q_lin + 1e-6; }

TEST(Compat, DefaultsFollowThePapersText) {
  const CompatOptions c;
  EXPECT_STREQ(ScaleDifferencesToString(c.scale_differences), "per_episode");
  EXPECT_STREQ(TrainingTransitionsToString(c.training_transitions), "within_episodes");
  EXPECT_STREQ(CommandFramesToString(c.command_frames), "transitions");
  EXPECT_STREQ(DelayRoundingToString(c.delay_rounding), "half_away");
  EXPECT_STREQ(RerunDelayStartToString(c.rerun_delay_start), "operator_seed");
  std::string error;
  EXPECT_TRUE(c.IsValid(&error)) << error;
}

TEST(Compat, EachSwitchReadsItsTwoNamesAndNothingElse) {
  DelayRounding r = DelayRounding::kHalfAway;
  EXPECT_TRUE(StringToDelayRounding("HALF_EVEN", &r));  // case-insensitive, as Ceres' StringTo
  EXPECT_EQ(r, DelayRounding::kHalfEven);
  EXPECT_FALSE(StringToDelayRounding("up", &r));
  EXPECT_EQ(r, DelayRounding::kHalfEven);  // unchanged on failure
  for (const ScaleDifferences v :
       {ScaleDifferences::kPerEpisode, ScaleDifferences::kConcatenated}) {
    ScaleDifferences back{};
    ASSERT_TRUE(StringToScaleDifferences(ScaleDifferencesToString(v), &back));
    EXPECT_EQ(back, v);
  }
  CommandFrames f{};
  EXPECT_TRUE(StringToCommandFrames("all_frames", &f));
  EXPECT_EQ(f, CommandFrames::kAllFrames);
  RerunDelayStart s{};
  EXPECT_TRUE(StringToRerunDelayStart("common_start", &s));
  EXPECT_EQ(s, RerunDelayStart::kCommonStart);
  TrainingTransitions t{};
  EXPECT_FALSE(StringToTrainingTransitions("within_episode", &t));
}

TEST(Compat, CommandFramesDecideWhetherTheFinalGoalEntersEq7) {
  const std::vector<Episode> eps = TwoEpisodes();
  const Episode* train[] = {&eps[0]};
  CompatOptions text, all;
  all.command_frames = CommandFrames::kAllFrames;
  // Transitions: a_0..a_2 = 0, 1, 2 -> first differences {1, 1}; the goal 100 never enters.
  EXPECT_DOUBLE_EQ(FitReferenceScales(train, ScaleOptions{}, text).ca[0], Scale(1.0));
  // All frames: {1, 1, 98}, h = 0.995 * 2 = 1.99 -> 1 + 0.99 * 97.
  EXPECT_DOUBLE_EQ(FitReferenceScales(train, ScaleOptions{}, all).ca[0], Scale(1 + 0.99 * 97));
  // The command standardization likewise: mean of {0, 1, 2} against {0, 1, 2, 100}.
  EXPECT_DOUBLE_EQ(FitStandardizer(train, 1e-6, text).a_mean[0], 1.0);
  EXPECT_DOUBLE_EQ(FitStandardizer(train, 1e-6, all).a_mean[0], 103.0 / 4.0);
  EXPECT_EQ(TransitionCommands(eps[0], text).rows(), 3);
  EXPECT_EQ(TransitionCommands(eps[0], all).rows(), 4);
}

TEST(Compat, ConcatenatedScaleDifferencesTakeTheEpisodeBoundaryJump) {
  const std::vector<Episode> eps = TwoEpisodes();
  const Episode* train[] = {&eps[1], &eps[0]};  // joined in id order whatever the split order
  CompatOptions text, joined;
  joined.scale_differences = ScaleDifferences::kConcatenated;
  // Per episode: six differences of 1.
  EXPECT_DOUBLE_EQ(FitReferenceScales(train, ScaleOptions{}, text).cz[0], Scale(1.0));
  // Joined 0 1 2 3 10 11 12 13: {1, 1, 1, 7, 1, 1, 1}, h = 0.995 * 6 = 5.97 -> 1 + 0.97 * 6.
  EXPECT_DOUBLE_EQ(FitReferenceScales(train, ScaleOptions{}, joined).cz[0], Scale(1 + 0.97 * 6));
}

TEST(Compat, ConcatenatedTrainingTransitionsPoolTheTrainEpisodes) {
  SimulatorOptions so;
  so.episodes = 40;
  so.min_frames = 45;
  so.max_frames = 60;
  const Dataset data = SimulateDataset(so, 0, LoadOptions{});
  RunOptions o;
  const PreparedData within = PrepareData(data, o);
  EXPECT_EQ(within.TrainingPool().size(), within.train.size());
  o.compat.training_transitions = TrainingTransitions::kConcatenated;
  const PreparedData joined = PrepareData(data, o);
  ASSERT_EQ(joined.TrainingPool().size(), 1u);
  std::int64_t frames = 0, lowest = data.episodes.size();
  for (const Episode* e : joined.train) {
    frames += e->frames();
    lowest = std::min(lowest, e->id);
  }
  EXPECT_EQ(joined.TrainingPool()[0]->frames(), frames);
  // Its first rows are the lowest-id train episode's, standardized as the per-episode ones are.
  const Episode* first = nullptr;
  for (const Episode* e : joined.train) first = e->id == lowest ? e : first;
  EXPECT_EQ(joined.TrainingPool()[0]->z.topRows(first->frames()), first->z);
  // Nothing else of the preparation changes.
  EXPECT_EQ(joined.scales.cz, within.scales.cz);
  EXPECT_EQ(joined.standardizer.z_mean, within.standardizer.z_mean);
}

TEST(Compat, DelayRoundingDiffersOnlyAtHalves) {
  EXPECT_EQ(DelaySteps(0.5, DelayRounding::kHalfAway), 2);  // round(1.5): 2 either way
  EXPECT_EQ(DelaySteps(0.5, DelayRounding::kHalfEven), 2);
  EXPECT_EQ(DelaySteps(1.5, DelayRounding::kHalfAway), 3);  // round(2.5)
  EXPECT_EQ(DelaySteps(1.5, DelayRounding::kHalfEven), 2);
  EXPECT_EQ(DelaySteps(2.5, DelayRounding::kHalfAway), 4);  // round(3.5): 4 either way
  EXPECT_EQ(DelaySteps(2.5, DelayRounding::kHalfEven), 4);
  EXPECT_EQ(DelaySteps(1.2, DelayRounding::kHalfEven), 2);
  EXPECT_EQ(DelaySteps(0.0, DelayRounding::kHalfEven), 1);
  // The start range follows l: j in {6, ..., K - 1 - l}.
  EXPECT_EQ(StartRange(Family::kDelay, 1.5, 32, DelayRounding::kHalfAway).second, 28);
  EXPECT_EQ(StartRange(Family::kDelay, 1.5, 32, DelayRounding::kHalfEven).second, 29);
}

}  // namespace
}  // namespace pcid::eval
