// The replay check on the real replay: PushTEnv reproduces the recorded PushT demonstrations.
#include "eval/physics/replay.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "eval/data/dataset.h"
#include "tests/common/test_util.h"

namespace pcid::physics {
namespace {

// The real replay with all five state columns and both command columns, every episode kept.
eval::Dataset LoadFullState(const std::string& dir) {
  eval::LoadOptions options;
  options.zarr_state_columns = {0, 1, 2, 3, 4};
  options.min_frames = 2;
  return eval::LoadDataset(dir + "/pusht_cchi_v7_replay.zarr", options);
}

TEST(Replay, RealEpisodesAreReproducedByThePhysics) {
  PCID_REQUIRE_REAL_DATA(dir);
  const eval::Dataset data = LoadFullState(dir);
  ASSERT_EQ(data.episodes.size(), 206u);
  int exact = 0, within_1px = 0;
  double worst_pusher = 0;
  for (const eval::Episode& e : data.episodes) {
    ReplayOptions options;
    options.episode = e.id;
    const ReplayDeviation d = ReplayEpisode(e.z, e.a, options);
    EXPECT_EQ(d.start, InitialState::kFirstFrame);
    EXPECT_EQ(d.frames, e.frames());
    worst_pusher = std::max(worst_pusher, d.pusher_px().max);
    exact += d.BlockWithin(1e-3, 1e-5);
    within_1px += d.BlockWithin(1.0, 0.01);
    if (!d.BlockWithin(1e-3, 1e-5)) {
      std::printf("episode %lld: block %.3g px %.3g rad from frame %lld of %lld\n",
                  static_cast<long long>(e.id), d.block_px().max, d.block_rad().max,
                  static_cast<long long>(
                      std::max(d.block_px().first_exceeding, d.block_rad().first_exceeding)),
                  static_cast<long long>(d.frames));
    }
  }
  std::printf("exact %d, within 1 px %d of %zu; worst pusher %.3g px\n", exact, within_1px,
              data.episodes.size(), worst_pusher);
  EXPECT_GE(exact, 200);
  EXPECT_EQ(within_1px, 206);
  EXPECT_LT(worst_pusher, 1e-4);  // float32 storage of ~500 px
}

TEST(Replay, AutoStartFallsBackToTheFirstFrameWhereTheIdIsNoSeed) {
  PCID_REQUIRE_REAL_DATA(dir);
  const eval::Dataset data = LoadFullState(dir);
  const eval::Episode& e = data.episodes[5];
  ReplayOptions options;
  options.start = InitialState::kAuto;
  options.episode = e.id;
  EXPECT_EQ(ReplayEpisode(e.z, e.a, options).start, InitialState::kResetSeed);
  options.episode = e.id + 1;  // another episode's seed: its state is not this first frame
  const ReplayDeviation d = ReplayEpisode(e.z, e.a, options);
  EXPECT_EQ(d.start, InitialState::kFirstFrame);
  options.episode = -1;
  EXPECT_EQ(ReplayEpisode(e.z, e.a, options).start, InitialState::kFirstFrame);
  options.start = InitialState::kResetSeed;
  EXPECT_THROW(ReplayEpisode(e.z, e.a, options), std::invalid_argument);
}

}  // namespace
}  // namespace pcid::physics
