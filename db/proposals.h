// A run's proposals as users take them out of pcid to score with their own monitor: every scored
// window of the run (a window with at least one score row: calibration, spread-calibration,
// nominal, perturbed, base and predicted windows; rollout windows are not scored) with its states
// and commands back in data units, and what the window is. `pcid export` writes them as CSV and
// NumPy .npz; `pcid import-scores` accepts scores for exactly these windows.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "db/database.h"

namespace pcid::db {

struct ProposalRow {
  std::int64_t window_id = 0;
  std::string role;  // vocabulary.h role::
  std::int64_t episode = 0, start = 0;
  std::string family;               // "" when the window is not perturbed
  double rho = 0.0;                 // NaN when the window is not perturbed
  std::int64_t base_window_id = 0;  // 0 when none (rerun protocol: the paired base window)
  std::int8_t label = -1;           // as labeled_scores: 1 perturbed, 0 nominal, -1 otherwise
  std::string source;               // the predictor of a 'predicted' window, else ""
  // A 'closed_loop' proposal (its step is `start`): whether the executed commands realised it,
  // and whether its episode succeeded; -1 for every other window.
  std::int8_t realised = -1, success = -1;
};

struct Proposals {
  std::int64_t run_id = 0;
  std::size_t horizon = 0, state_dim = 0, command_dim = 0;  // K, d_z, d_a
  std::vector<ProposalRow> rows;                            // in window_id order
  // Row-major: states[(n * (K + 1) + t) * d_z + j], commands[(n * K + t) * d_a + k]; data units:
  // x = x~ (std + epsilon) + mean with the run's stored train-split statistics (the standardization
  // of eq. 4, inverted), so they equal the proposal the data held up to rounding.
  std::vector<double> states, commands;
};

// The scored windows of the run, in window_id order.
std::vector<std::int64_t> ScoredWindowIds(Database& db, std::int64_t run_id);

// The run's proposals. std::runtime_error for a run that does not exist or has none.
Proposals ReadProposals(Database& db, std::int64_t run_id);

// "[[a, b], [c, d]]" (the windows table's form) -> rows of numbers; std::runtime_error naming
// `what` on anything else.
std::vector<std::vector<double>> ParseMatrixJson(const std::string& json, const std::string& what);

// CSV: a header, then one line per proposal: window_id, role, family, rho, episode, start,
// base_window_id, label, source, realised, success, then z_<t>_<j> for t = 0..K, j < d_z and
// a_<t>_<k> for t < K, k < d_a, every number printed to round-trip. Empty fields for NULLs (and
// for realised, success of windows that are not closed-loop proposals).
void WriteProposalsCsv(const Proposals& p, const std::string& path);
// NumPy .npz: window_id, episode, start, base_window_id (int64, N), role, family, source (str, N),
// rho (float64, N; NaN for none), label, realised, success (int8, N; -1 for none), states
// (float64, N x K+1 x d_z), commands (float64, N x K x d_a).
void WriteProposalsNpz(const Proposals& p, const std::string& path);

}  // namespace pcid::db
