// The cluster bootstrap of AUC and AP over independent units (for pcid: test episodes).
//
// A replicate draws C clusters with replacement from the C clusters present; every row whose
// cluster was drawn enters with the cluster's multiplicity as its weight. AUC and AP are then the
// weighted forms of the definitions in metrics.h:
//   AUC_w = sum_p sum_q w_p w_q c_pq / (sum_p w_p sum_q w_q)   (half credit for ties),
//   AP_w  = sum_n (R_n - R_{n-1}) P_n with R, P computed from weighted counts, tied scores one
//           threshold,
// which equal the unweighted metrics on the rows duplicated by multiplicity. Each channel is
// sorted once; a replicate is one linear pass of weighted rank sums (no re-sorting). Replicate r
// draws its clusters from Rng(DeriveSeed(seed, {r})), so replicate values depend on (seed, r)
// only: the same across channels (paired differences share replicates), across thread counts,
// and regenerable from the seed.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace pcid::stats {

// One score channel over a fixed set of rows, pre-sorted for weighted evaluation.
class RankedScores {
 public:
  // cluster[i] in [0, num_clusters). Scores must not be NaN.
  RankedScores(std::span<const double> scores, std::span<const std::uint8_t> positive,
               std::span<const std::int32_t> cluster, std::int32_t num_clusters);

  struct Metrics {
    double auc = 0.0;
    double ap = 0.0;
  };
  // AUC and AP with row weight cluster_weight[cluster[row]]. NaN where a class has zero weight.
  Metrics Evaluate(std::span<const double> cluster_weight) const;

  std::int32_t num_clusters() const { return num_clusters_; }
  std::size_t size() const { return cluster_.size(); }

 private:
  std::int32_t num_clusters_;
  std::vector<std::int32_t> cluster_;     // rows in descending score order
  std::vector<std::uint8_t> positive_;    // same order
  std::vector<std::uint32_t> group_end_;  // end (exclusive) of each tie group
  std::vector<double> pos_per_cluster_, neg_per_cluster_;
};

struct BootstrapOptions {
  std::int64_t replicates = 2000;
  std::uint64_t seed = 0;
  int num_threads = 2;
};

// Cluster multiplicities of replicate r (sum = num_clusters).
void ReplicateCounts(std::uint64_t seed, std::int64_t replicate, std::int32_t num_clusters,
                     std::vector<double>& counts);

// auc[k][r], ap[k][r] for every channel k and replicate r. All channels must share clusters.
void ClusterBootstrap(std::span<const RankedScores* const> channels,
                      const BootstrapOptions& options, std::vector<std::vector<double>>& auc,
                      std::vector<std::vector<double>>& ap);

// Leave-one-cluster-out values (for BCa's acceleration): jack_auc[c] with cluster c removed.
void ClusterJackknife(const RankedScores& channel, std::vector<double>& jack_auc,
                      std::vector<double>& jack_ap);

}  // namespace pcid::stats
