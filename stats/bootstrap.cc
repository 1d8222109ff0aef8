#include "stats/bootstrap.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <thread>

#include "stats/random.h"

namespace pcid::stats {

RankedScores::RankedScores(std::span<const double> scores, std::span<const std::uint8_t> positive,
                           std::span<const std::int32_t> cluster, std::int32_t num_clusters)
    : num_clusters_(num_clusters) {
  const std::size_t n = scores.size();
  if (positive.size() != n || cluster.size() != n) {
    throw std::invalid_argument("RankedScores: scores, labels and clusters differ in length");
  }
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  for (double s : scores) {
    if (std::isnan(s)) throw std::invalid_argument("RankedScores: NaN score");
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return scores[a] > scores[b]; });
  cluster_.resize(n);
  positive_.resize(n);
  pos_per_cluster_.assign(static_cast<std::size_t>(num_clusters), 0.0);
  neg_per_cluster_.assign(static_cast<std::size_t>(num_clusters), 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t c = cluster[order[i]];
    if (c < 0 || c >= num_clusters)
      throw std::invalid_argument("RankedScores: cluster out of range");
    cluster_[i] = c;
    positive_[i] = positive[order[i]] ? 1 : 0;
    (positive_[i] ? pos_per_cluster_ : neg_per_cluster_)[static_cast<std::size_t>(c)] += 1.0;
    if (i + 1 == n || scores[order[i + 1]] != scores[order[i]]) {
      group_end_.push_back(static_cast<std::uint32_t>(i + 1));
    }
  }
}

RankedScores::Metrics RankedScores::Evaluate(std::span<const double> w) const {
  double w_pos = 0.0, w_neg = 0.0;
  for (std::int32_t c = 0; c < num_clusters_; ++c) {
    w_pos += w[static_cast<std::size_t>(c)] * pos_per_cluster_[static_cast<std::size_t>(c)];
    w_neg += w[static_cast<std::size_t>(c)] * neg_per_cluster_[static_cast<std::size_t>(c)];
  }
  Metrics m;
  if (w_pos <= 0.0) {
    m.auc = m.ap = std::numeric_limits<double>::quiet_NaN();
    return m;
  }
  // Descending pass over tie groups: positives in a group beat every negative below it and tie
  // with the negatives inside it; the group enters the precision-recall curve as one threshold.
  double neg_above = 0.0, tp = 0.0, auc_num = 0.0, ap = 0.0;
  std::uint32_t i = 0;
  for (const std::uint32_t end : group_end_) {
    double gp = 0.0, g = 0.0;  // positive weight, all weight of the group (branch-free)
    for (; i < end; ++i) {
      const double wi = w[static_cast<std::size_t>(cluster_[i])];
      g += wi;
      gp += wi * positive_[i];
    }
    const double gn = g - gp;
    auc_num += gp * (w_neg - neg_above - gn) + 0.5 * gp * gn;
    neg_above += gn;
    tp += gp;
    // Branch-free: a group without positive weight adds 0 (its denominator is kept nonzero).
    ap += (gp / w_pos) * (tp / std::max(tp + neg_above, std::numeric_limits<double>::min()));
  }
  m.auc = w_neg > 0.0 ? auc_num / (w_pos * w_neg) : std::numeric_limits<double>::quiet_NaN();
  m.ap = ap;
  return m;
}

void ReplicateCounts(std::uint64_t seed, std::int64_t replicate, std::int32_t num_clusters,
                     std::vector<double>& counts) {
  counts.assign(static_cast<std::size_t>(num_clusters), 0.0);
  Rng rng(DeriveSeed(seed, {static_cast<std::uint64_t>(replicate)}));
  for (std::int32_t k = 0; k < num_clusters; ++k) {
    counts[static_cast<std::size_t>(rng.UniformInt(0, num_clusters - 1))] += 1.0;
  }
}

void ClusterBootstrap(std::span<const RankedScores* const> channels, const BootstrapOptions& o,
                      std::vector<std::vector<double>>& auc, std::vector<std::vector<double>>& ap) {
  const std::size_t K = channels.size();
  auc.assign(K, std::vector<double>(static_cast<std::size_t>(o.replicates)));
  ap.assign(K, std::vector<double>(static_cast<std::size_t>(o.replicates)));
  if (K == 0) return;
  const std::int32_t C = channels[0]->num_clusters();
  for (const RankedScores* ch : channels) {
    if (ch->num_clusters() != C) throw std::invalid_argument("ClusterBootstrap: cluster mismatch");
  }
  std::atomic<std::int64_t> next{0};
  auto worker = [&] {
    std::vector<double> counts;
    constexpr std::int64_t kBlock = 64;
    for (std::int64_t begin = next.fetch_add(kBlock); begin < o.replicates;
         begin = next.fetch_add(kBlock)) {
      for (std::int64_t r = begin; r < std::min(o.replicates, begin + kBlock); ++r) {
        ReplicateCounts(o.seed, r, C, counts);
        for (std::size_t k = 0; k < K; ++k) {
          const RankedScores::Metrics m = channels[k]->Evaluate(counts);
          auc[k][static_cast<std::size_t>(r)] = m.auc;
          ap[k][static_cast<std::size_t>(r)] = m.ap;
        }
      }
    }
  };
  const int threads = std::max(1, o.num_threads);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
}

void ClusterJackknife(const RankedScores& channel, std::vector<double>& jack_auc,
                      std::vector<double>& jack_ap) {
  const std::int32_t C = channel.num_clusters();
  std::vector<double> w(static_cast<std::size_t>(C), 1.0);
  jack_auc.resize(static_cast<std::size_t>(C));
  jack_ap.resize(static_cast<std::size_t>(C));
  for (std::int32_t c = 0; c < C; ++c) {
    w[static_cast<std::size_t>(c)] = 0.0;
    const RankedScores::Metrics m = channel.Evaluate(w);
    jack_auc[static_cast<std::size_t>(c)] = m.auc;
    jack_ap[static_cast<std::size_t>(c)] = m.ap;
    w[static_cast<std::size_t>(c)] = 1.0;
  }
}

}  // namespace pcid::stats
