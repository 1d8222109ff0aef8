// The results database: a documented SQLite contract that users query directly
// (docs/database.md; vocabulary in db/vocabulary.h). This layer knows runs, windows, score
// channels and metrics as generic rows; it knows nothing of PushT or of how a score is computed.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "db/database.h"
#include "db/run_lifecycle.h"
#include "db/schema.h"

namespace pcid::db {

// What the runs table says of one run.
struct RunRow {
  std::int64_t run_id = 0;
  std::string uuid, label, status, protocol, config, data_source, data_sha256, code_version;
  std::string started_at, finished_at, error, model_path, host, heartbeat_at;
  std::int64_t seed = 0, pid = 0;
};

struct WindowRow {
  std::int64_t run_id = 0;
  std::string role;  // schema.h role::
  std::int64_t episode = 0;
  std::int64_t start = 0;
  std::optional<std::string> family;
  std::optional<double> rho;
  std::optional<std::int64_t> base_window_id;
  std::string states_json;
  std::string commands_json;
  std::optional<std::string> source;  // the predictor of a 'predicted' window
};

// The Ceres summary of one fit.
struct FitRow {
  std::int64_t run_id = 0;
  std::string predictor;
  std::int64_t member = 0;
  std::string minimizer;
  std::int64_t iterations = 0;
  double initial_cost = 0.0, final_cost = 0.0;
  std::string termination;
  double seconds = 0.0;
  std::int64_t num_residuals = 0, num_parameters = 0;
  std::string message;
};

// A fitted network's parameters, stored as soon as its fit ends so that a resumed run does not
// refit it: the architecture as JSON text and theta as little-endian doubles.
struct FittedModelRow {
  std::string predictor;
  std::int64_t member = 0;
  std::string architecture;
  std::vector<double> theta;
};

// One interval of one metric (docs/database.md lists the methods and subsets).
struct IntervalRow {
  std::int64_t run_id = 0;
  std::string channel, subset, metric, method;
  double level = 0.95;
  std::optional<double> estimate, lower, upper;
  std::optional<std::int64_t> replicates, seed;
};

struct PairedTestRow {
  std::int64_t run_id = 0;
  std::string channel_a, channel_b, subset, method;
  double auc_a = 0, auc_b = 0, difference = 0, variance = 0, z = 0, p_value = 1;
};

// One entry of the run's channel catalogue (eval/monitor/channel_catalogue.h).
struct ChannelRow {
  std::string channel;
  std::int64_t position = 0;
  std::string kind;  // "score", "component" or "decision"
  std::string label, definition, equation, table1_row, supports, does_not_establish;
  bool diagnostic_vector = false, binary = false;
  std::optional<double> paper_auc, paper_ap;
  // An imported channel's provenance (pcid import-scores); empty for pcid's own channels.
  std::string direction, source_file, source_sha256, imported_at;
};

// One score of one window, joined with what the window is.
struct ScoreRow {
  std::int64_t window_id = 0;
  std::string role;
  std::int64_t episode = 0;
  std::optional<std::string> family;
  std::optional<double> rho;
  double value = 0.0;
  std::optional<std::string> source;  // the predictor of a 'predicted' window
};

class ResultsStore {
 public:
  // Opens or creates the database file and its schema (upgrading an older one). Refuses a file
  // written by a newer schema.
  explicit ResultsStore(const std::string& path);
  ~ResultsStore();

  Database& db() { return db_; }

  // Row writers. Callers group them in a Transaction; statements are prepared once and reused.
  void SetParam(std::int64_t run_id, const std::string& name, double value);
  // A parameter that is text (value NULL), e.g. why a channel is off.
  void SetTextParam(std::int64_t run_id, const std::string& name, const std::string& text);
  void InsertEpisode(std::int64_t run_id, std::int64_t episode, const std::string& split,
                     std::int64_t frames);
  std::int64_t InsertWindow(const WindowRow& row);
  // The number under which the run's scores of `channel` are stored (score_channels), made on
  // first use: the run's next number. Writers resolve it once and then insert by number.
  std::int64_t ScoreChannel(std::int64_t run_id, const std::string& channel);
  // One score (higher is anomalous) of a window of the run; the window must be the run's.
  void InsertScore(std::int64_t run_id, std::int64_t channel_no, std::int64_t window_id,
                   double value);
  // A channel's scores of many windows in one statement (window_ids[i] scores values[i]); rows
  // in window order after the run's last channel are appended without a search. Equal to
  // InsertScore for each pair, and much faster.
  void InsertScores(std::int64_t run_id, std::int64_t channel_no,
                    std::span<const std::int64_t> window_ids, std::span<const double> values);
  void InsertMetric(std::int64_t run_id, const std::string& channel, const std::string& subset,
                    std::string_view metric, double value);
  void InsertFit(const FitRow& fit);
  void InsertFittedModel(std::int64_t run_id, const FittedModelRow& row);
  void InsertRollout(std::int64_t run_id, const std::string& predictor, std::int64_t window_id,
                     double rmse);
  void SetModelPath(std::int64_t run_id, const std::string& path);
  void InsertInterval(const IntervalRow& row);
  void InsertPairedTest(const PairedTestRow& row);
  void InsertChannel(std::int64_t run_id, const ChannelRow& row);
  // The simulated states of a window (table simulated_windows), as JSON rows in data units.
  void InsertSimulatedWindow(std::int64_t window_id, const std::string& states_json);

  // Readers. Run, Param and TextParam are queries.h's ReadRun, Param and TextParam on db().
  std::optional<RunRow> Run(std::int64_t run_id);
  std::optional<double> Param(std::int64_t run_id, const std::string& name);
  std::optional<std::string> TextParam(std::int64_t run_id, const std::string& name);
  std::vector<std::string> Channels(std::int64_t run_id);
  // Every score of `channel` in the run, for windows whose role is one of `roles`, ordered by
  // window_id.
  std::vector<ScoreRow> Scores(std::int64_t run_id, const std::string& channel,
                               const std::vector<std::string>& roles);
  std::vector<FittedModelRow> FittedModels(std::int64_t run_id);
  std::vector<FitRow> Fits(std::int64_t run_id);

 private:
  // Whether `roles` hold under a quarter of the run's windows, which picks Scores' plan. Kept
  // per run and roles until this store inserts a window: a count that another writer has made
  // stale can only make a read slower, never change its rows.
  bool FewWindows(std::int64_t run_id, const std::vector<std::string>& roles);

  struct Prepared;
  Database db_;
  std::unique_ptr<Prepared> prepared_;
  std::map<std::string, bool> few_windows_;
};

}  // namespace pcid::db
