#include "eval/protocol/metrics_writer.h"

#include <map>
#include <string>
#include <vector>

#include "db/schema.h"
#include "eval/monitor/channel_catalogue.h"
#include "stats/metrics.h"

namespace pcid::eval {
namespace {

// Binary channels (the trigger and the legacy S > 1 trigger) also get their rates.
bool IsBinary(const std::string& channel) {
  const std::optional<ChannelId> id = ChannelByName(channel);
  return id && Info(*id).binary;
}

double Sum(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s;
}

void WriteSubset(db::ResultsStore& store, std::int64_t run_id, const std::string& channel,
                 const std::string& subset, const std::vector<double>& positives,
                 const std::vector<double>& negatives) {
  const double np = static_cast<double>(positives.size());
  const double nn = static_cast<double>(negatives.size());
  store.InsertMetric(run_id, channel, subset, "auc", stats::RocAuc(positives, negatives));
  store.InsertMetric(run_id, channel, subset, "ap", stats::AveragePrecision(positives, negatives));
  store.InsertMetric(run_id, channel, subset, "n_pos", np);
  store.InsertMetric(run_id, channel, subset, "n_neg", nn);
  store.InsertMetric(run_id, channel, subset, "prevalence", np / (np + nn));
  if (IsBinary(channel)) {  // detection rate on this subset's positives
    store.InsertMetric(run_id, channel, subset, "rate", Sum(positives) / np);
  }
}

}  // namespace

void WriteMetrics(db::ResultsStore& store, std::int64_t run_id) {
  const std::vector<std::string> roles = {std::string(db::role::kNominal),
                                          std::string(db::role::kPerturbed)};
  for (const std::string& channel : store.Channels(run_id)) {
    std::vector<double> negatives, pooled;
    std::map<std::string, std::vector<double>> by_subset;
    for (const db::ScoreRow& r : store.Scores(run_id, channel, roles)) {
      if (r.role == db::role::kNominal) {
        negatives.push_back(r.value);
        continue;
      }
      pooled.push_back(r.value);
      by_subset[db::FamilySubset(r.family.value_or(""))].push_back(r.value);
      by_subset[db::CellSubset(r.family.value_or(""), r.rho.value_or(0.0))].push_back(r.value);
    }
    by_subset[std::string(db::subset::kPooled)] = std::move(pooled);
    for (const auto& [subset, positives] : by_subset) {
      if (positives.empty() || negatives.empty()) continue;
      WriteSubset(store, run_id, channel, subset, positives, negatives);
    }
    if (IsBinary(channel) && !negatives.empty()) {  // false-alarm rate on nominal test rows
      store.InsertMetric(run_id, channel, std::string(db::subset::kNominal), "rate",
                         Sum(negatives) / double(negatives.size()));
    }
  }
}

}  // namespace pcid::eval
