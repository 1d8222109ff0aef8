// The metrics stage: AUC, AP and row counts from the score rows in the database, nominal test
// rows negative and perturbed rows positive, for every channel, pooled, per family and per
// (family, rho) cell (db/schema.h subsets); for the binary channels (the trigger, the legacy
// S > 1 trigger) also the detection rate per subset and the false-alarm rate on the nominal rows.
#pragma once

#include <cstdint>

#include "db/results_store.h"

namespace pcid::eval {

// Inside the caller's transaction.
void WriteMetrics(db::ResultsStore& store, std::int64_t run_id);

}  // namespace pcid::eval
