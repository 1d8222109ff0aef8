// Cluster-bootstrap speed: R replicates x 14 channels over the default protocol's 5,950 test rows
// (700 nominal + 5,250 perturbed) spread over 31 test episodes, on `threads` threads.
// Usage: bootstrap_bench [replicates=10000] [threads=2]. Scores are synthetic (the cost does not
// depend on their values, only on rows, ties and clusters); one channel is 0/1 like `trigger`.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "stats/bootstrap.h"
#include "stats/random.h"

int main(int argc, char** argv) {
  using namespace pcid::stats;
  const std::int64_t replicates = argc > 1 ? std::atoll(argv[1]) : 10000;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  constexpr int kRows = 5950, kNegatives = 700, kChannels = 14, kClusters = 31;
  Rng rng(5);
  std::vector<std::uint8_t> positive(kRows);
  std::vector<std::int32_t> cluster(kRows);
  for (int i = 0; i < kRows; ++i) {
    positive[i] = i >= kNegatives;
    cluster[i] = static_cast<std::int32_t>(rng.UniformInt(0, kClusters - 1));
  }
  std::vector<RankedScores> channels;
  for (int k = 0; k < kChannels; ++k) {
    std::vector<double> s(kRows);
    for (int i = 0; i < kRows; ++i) {
      s[i] = k == kChannels - 1 ? double(rng.Uniform() < (positive[i] ? 0.9 : 0.05))
                                : rng.Normal() + (positive[i] ? 1.0 + 0.1 * k : 0.0);
    }
    channels.emplace_back(s, positive, cluster, kClusters);
  }
  std::vector<const RankedScores*> ptrs;
  for (const auto& c : channels) ptrs.push_back(&c);
  BootstrapOptions o;
  o.replicates = replicates;
  o.num_threads = threads;
  std::vector<std::vector<double>> auc, ap;
  const auto t0 = std::chrono::steady_clock::now();
  ClusterBootstrap(ptrs, o, auc, ap);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "cluster bootstrap: %lld replicates x %d channels x %d rows (%d clusters), %d threads: "
      "%.3f s (AUC and AP per replicate; target <= 5 s)\n",
      static_cast<long long>(replicates), kChannels, kRows, kClusters, threads, secs);
  std::printf("check: channel 0 replicate 0 AUC %.6f AP %.6f\n", auc[0][0], ap[0][0]);
  return secs <= 5.0 ? 0 : 1;
}
