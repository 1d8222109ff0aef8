// Online scoring speed: one 32-step proposal through Monitor::Score (standardize, every
// empirical channel, the M-member ensemble's d_rms / r_spread / u, the plant channel, d_max and
// the trigger), on one core.
//
// The model set comes from PCID_BENCH_MODEL (a file written by `pcid run`) or, when unset, from a
// default run on the embedded simulator written to a temporary database first.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "eval/app/run_command.h"
#include "eval/monitor/monitor.h"
#include "stats/random.h"

namespace {

using namespace pcid::eval;

ModelSet LoadOrFit() {
  if (const char* path = std::getenv("PCID_BENCH_MODEL"); path && *path) return LoadModelSet(path);
  Config c = DefaultConfig();
  const auto dir = std::filesystem::temp_directory_path() / "pcid-bench";
  std::filesystem::create_directories(dir);
  c.db = (dir / "bench.sqlite").string();
  c.model_out = (dir / "bench.model.json").string();
  std::ostringstream log;
  ExecuteRun(c, log);
  return LoadModelSet(c.model_out);
}

void BM_MonitorScore(benchmark::State& state) {
  static const ModelSet models = LoadOrFit();
  Monitor monitor(models);
  // A smooth proposal in pixel units around the workspace centre.
  const int K = models.shape.horizon;
  Proposal p(models.shape);
  pcid::stats::Rng rng(1);
  Eigen::RowVector2d x(256, 256);
  for (int i = 0; i <= K; ++i) {
    p.states.row(i) = x;
    if (i < K) p.commands.row(i) = x + Eigen::RowVector2d(8 * rng.Normal(), 8 * rng.Normal());
    x += Eigen::RowVector2d(3.0, -2.0);
  }
  double sink = 0;
  for (auto _ : state) {
    const MonitorResult r = monitor.Score(p);
    sink += r.scores[ChannelId::kDMax];
    benchmark::DoNotOptimize(sink);
  }
  state.counters["members"] = static_cast<double>(models.ensemble.size());
}
BENCHMARK(BM_MonitorScore)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
