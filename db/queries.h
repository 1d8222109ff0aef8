// Read-side queries over the results schema shared by the protocol, the interval writer, the
// report generators and `pcid compare`.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "db/database.h"

namespace pcid::db {

// Mean and sample standard deviation (n - 1; NaN for n < 2) of a predictor's rollout RMSE.
struct RolloutSummary {
  double mean = 0.0;
  double std = 0.0;
  std::int64_t count = 0;
};
RolloutSummary RolloutStats(Database& db, std::int64_t run_id, const std::string& predictor);

// The run's test episodes in episode-id order, mapped to 0, 1, 2, ...: the resampling units of
// the cluster bootstrap.
std::map<std::int64_t, std::int32_t> TestEpisodeIndex(Database& db, std::int64_t run_id);

// The perturbation families of a run in the order their rows were written, and its rho values
// in increasing order.
std::vector<std::string> PerturbedFamilies(Database& db, std::int64_t run_id);
std::vector<double> PerturbedRhos(Database& db, std::int64_t run_id);

}  // namespace pcid::db
