// The evaluation protocol (paper section 4): split, standardization, reference scales, window
// sampling, perturbation, scoring, and the database rows of one run.
//
// Sampling: a window is drawn by choosing an episode of the split uniformly, then a valid start
// uniformly (0 <= start <= frames - 33), both with replacement.
//
// fixed protocol: B calibration windows from calibration episodes; `nominal_windows` nominal test
//   windows; for every (family, rho) cell `windows_per_cell` independently resampled test windows,
//   each perturbed with its own operator draws.
// rerun protocol: as fixed for calibration and nominal windows, but one bank of
//   `windows_per_cell` base test windows (role 'base') is shared by every cell, and the operator's
//   random draws for a family and base window are reused at every rho, so cells are paired
//   across rho (perturbed rows carry base_window_id).
//
// Before sampling, every predictor is fitted on the train split (training.h); calibration
// windows fix c_sr (a separate draw of B_sr windows, role 'spread_calibration') and tau per
// channel (the B calibration windows); `rollout_windows` test windows starting at frame >= 4
// (role 'rollout') give rollout RMSE per predictor.
//
// Every random stream is derived from the run seed and a fixed tag (see rng.h), so the same
// config and seed give bit-identical rows.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "db/results_store.h"
#include "eval/channels.h"
#include "eval/config.h"
#include "eval/dataset.h"
#include "eval/empirical.h"
#include "eval/random.h"
#include "eval/standardize.h"
#include "eval/window.h"

namespace pcid::eval {
struct FitProgress;
}

namespace pcid::eval {

// The run's data after the split, in standardized coordinates.
struct PreparedData {
  std::vector<Episode> standardized;  // every retained episode, standardized, in dataset order
  std::vector<std::string> split;     // split name of standardized[i]
  std::vector<const Episode*> train, calibration, test;
  Standardizer standardizer;
  ReferenceScales scales;
};

// Splits (floor(train N) / floor(calibration N) / rest, after a seeded permutation or in index
// order), fits the standardizer on train frames and the reference scales on train episodes.
PreparedData PrepareData(const Dataset& data, const Config& config);

// Draws one window from the pool: episode uniformly, then start uniformly.
Window SampleWindow(const std::vector<const Episode*>& pool, Rng& rng);

using ProgressFn =
    std::function<void(const std::string& stage, std::int64_t done, std::int64_t total)>;

struct RunSummary {
  std::int64_t run_id = 0;
  std::int64_t windows = 0;
  std::int64_t score_rows = 0;
  std::string model_path;  // where the fitted model set was saved
};

// Writes the whole run into `store` (run_params, episodes, windows, scores, metrics) for an
// already-begun run and marks it complete. Throws on failure; the caller marks the run failed.
// `fits` (may be null) sees every predictor fit.
RunSummary WriteRun(const Config& config, const Dataset& data, db::ResultsStore& store,
                    std::int64_t run_id, const ProgressFn& progress, FitProgress* fits);

// The threshold index k = 1 + ceil(level (B - 1)) (eq. 17); 571 for B = 600 at level 0.95.
std::int64_t ThresholdIndex(std::int64_t calibration_windows, double level);

// Computes metrics from the score rows in the database (nominal test rows negative, perturbed
// rows positive): AUC and AP pooled, per family and per (family, rho) cell, for every channel,
// plus n_pos, n_neg and prevalence per subset.
void WriteMetrics(db::ResultsStore& store, std::int64_t run_id);

// "cell:<family>:<rho>" with rho printed in its shortest round-trip form.
std::string CellSubset(const std::string& family, double rho);
std::string FormatDouble(double v);

}  // namespace pcid::eval
