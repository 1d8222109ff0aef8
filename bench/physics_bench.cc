// PushT physics speed: control steps per second of PushTEnv (one step = 10 Chipmunk substeps of
// the PD law), on one core.
//
//   BM_StepFree      the pusher moves on a random walk of goals far from the block (no contact).
//   BM_StepPushing   the pusher's goals sweep through the T-block, so most steps are in contact.
//   BM_ReplayRecorded  every real episode replayed from its first state (PCID_DATA_DIR or
//                    ../shared/data/pusht), as `pcid replay` does, per control step.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "eval/data/dataset.h"
#include "eval/physics/pusht.h"
#include "eval/physics/replay.h"

namespace {

using pcid::physics::PushTEnv;
using pcid::physics::PushTState;

// Runs `steps` control steps toward goal(step) per iteration; counts items as control steps.
template <typename Goal>
void RunSteps(benchmark::State& state, const PushTState& start, Goal goal) {
  PushTEnv env;
  env.Reset(start);
  std::int64_t step = 0, touched = 0;
  for (auto _ : state) {
    env.Step(goal(step));
    touched += env.BlockTouched();
    if (++step % 300 == 0) env.Reset(start);  // an episode's length
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["contact_fraction"] = double(touched) / double(std::max<std::int64_t>(step, 1));
}

void BM_StepFree(benchmark::State& state) {
  PushTState start;
  start << 80, 80, 380, 380, 0.5;
  RunSteps(state, start, [](std::int64_t t) {
    return Eigen::Vector2d(80 + 40 * std::sin(0.05 * double(t)),
                           80 + 40 * std::cos(0.07 * double(t)));
  });
}
BENCHMARK(BM_StepFree);

void BM_StepPushing(benchmark::State& state) {
  PushTState start;
  start << 256, 150, 256, 256, 0.0;
  RunSteps(state, start, [](std::int64_t t) {
    const double phase = 0.1 * double(t % 300);
    return Eigen::Vector2d(256 + 60 * std::sin(phase), 200 + 120 * std::sin(0.5 * phase));
  });
}
BENCHMARK(BM_StepPushing);

void BM_ReplayRecorded(benchmark::State& state) {
  const char* env_dir = std::getenv("PCID_DATA_DIR");
  const std::string dir = env_dir && *env_dir ? env_dir : PCID_BENCH_DATA_DIR;
  const std::string zarr = dir + "/pusht_cchi_v7_replay.zarr";
  if (!std::filesystem::exists(zarr)) {
    state.SkipWithError(("real data not found at " + zarr).c_str());
    return;
  }
  pcid::eval::LoadOptions options;
  options.zarr_state_columns = {0, 1, 2, 3, 4};
  options.min_frames = 2;
  const pcid::eval::Dataset data = pcid::eval::LoadDataset(zarr, options);
  std::int64_t steps = 0;
  for (auto _ : state) {
    for (const pcid::eval::Episode& e : data.episodes) {
      benchmark::DoNotOptimize(pcid::physics::ReplayEpisode(e.z, e.a));
      steps += e.frames() - 1;
    }
  }
  state.SetItemsProcessed(steps);
}
BENCHMARK(BM_ReplayRecorded)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
