// Which windows a run scores (paper section 4). A window is drawn by choosing an episode of the
// split uniformly, then a valid start uniformly (0 <= start <= frames - (K + 1)), both with
// replacement.
//
// fixed protocol: B calibration windows from calibration episodes; `nominal_windows` nominal test
//   windows; for every (family, rho) cell `windows_per_cell` independently resampled test windows,
//   each perturbed with its own operator draws.
// rerun protocol: as fixed for calibration and nominal windows, but one bank of
//   `windows_per_cell` base test windows (role 'base') is shared by every cell, and the operator's
//   random draws for a family and base window come from the same seed at every rho (perturbed
//   rows carry base_window_id).
// Both: B_sr spread-calibration windows from calibration episodes (role 'spread_calibration'), for
//   c_sr; and `rollout_windows` test windows starting at frame H or later (role 'rollout'), for
//   rollout RMSE.
//
// Every random stream is derived from the run seed and a fixed tag (stats/random.h), so the same
// options and seed give bit-identical windows.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "eval/monitor/rollout.h"
#include "eval/monitor/window.h"
#include "eval/protocol/options.h"
#include "eval/protocol/prepare.h"
#include "stats/random.h"

namespace pcid::eval {

// Draws one window of the given shape from the pool: episode uniformly, then start uniformly.
Window SampleWindow(const std::vector<const Episode*>& pool, const ProposalShape& shape,
                    stats::Rng& rng);

struct PendingWindow {
  Window window;
  std::string role;  // db/schema.h role::
  std::optional<std::string> family;
  std::optional<double> rho;
  std::int64_t base_index = -1;       // index into the pending list of the base window (rerun)
  std::optional<std::string> source;  // role 'predicted': the predictor whose rollout it is
};

// Every scored window of the run, in the order they are written: calibration, nominal, (rerun:
// base), perturbed cells family by family and rho by rho, spread calibration.
std::vector<PendingWindow> SampleScoredWindows(const RunOptions& options, const PreparedData& data);

// The rollout windows with their recorded context; empty when no test episode is long enough.
std::vector<RolloutWindow> SampleRolloutWindows(const RunOptions& options,
                                                const PreparedData& data);

}  // namespace pcid::eval
