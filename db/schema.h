// The results database's vocabulary, defined once: window roles, episode splits, run statuses,
// interval methods and metric subsets. The schema's CHECK constraints, the writers, the readers
// and the reports all use these names; nothing else spells them.
#pragma once

#include <array>
#include <string>
#include <string_view>

namespace pcid::db {

// Bumped whenever a table or column changes meaning; stored in schema_info. Version 2 added
// runs.host / pid / heartbeat_at, and the channels, stages and fitted_models tables; version 3 the
// replays and replay_deviations tables. An older file is upgraded in place when opened.
inline constexpr int kSchemaVersion = 3;

namespace role {
inline constexpr std::string_view kCalibration = "calibration";               // B windows for tau
inline constexpr std::string_view kSpreadCalibration = "spread_calibration";  // B_sr for c_sr
inline constexpr std::string_view kNominal = "nominal";      // test windows, the negatives
inline constexpr std::string_view kPerturbed = "perturbed";  // operator applied, the positives
inline constexpr std::string_view kBase = "base";            // rerun protocol: the shared base bank
inline constexpr std::string_view kRollout = "rollout";      // rollout-RMSE windows (no scores)
inline constexpr std::string_view kPredicted = "predicted";  // a predictor's forecast as proposal
}  // namespace role
inline constexpr std::array<std::string_view, 7> kRoles = {
    role::kCalibration, role::kSpreadCalibration, role::kNominal,  role::kPerturbed,
    role::kBase,        role::kRollout,           role::kPredicted};

namespace protocol {
inline constexpr std::string_view kFixed = "fixed";  // cells resampled independently
inline constexpr std::string_view kRerun = "rerun";  // cells share one base bank
}  // namespace protocol
inline constexpr std::array<std::string_view, 2> kProtocols = {protocol::kFixed, protocol::kRerun};

namespace split {
inline constexpr std::string_view kTrain = "train";
inline constexpr std::string_view kCalibration = "calibration";
inline constexpr std::string_view kTest = "test";
}  // namespace split
inline constexpr std::array<std::string_view, 3> kSplits = {split::kTrain, split::kCalibration,
                                                            split::kTest};

namespace status {
inline constexpr std::string_view kRunning = "running";
inline constexpr std::string_view kComplete = "complete";
inline constexpr std::string_view kFailed = "failed";
}  // namespace status
inline constexpr std::array<std::string_view, 3> kStatuses = {status::kRunning, status::kComplete,
                                                              status::kFailed};

namespace method {
inline constexpr std::string_view kClusterBootstrap = "cluster_bootstrap";
inline constexpr std::string_view kBca = "bca";
inline constexpr std::string_view kDeLong = "delong";
inline constexpr std::string_view kWilson = "wilson";
}  // namespace method
inline constexpr std::array<std::string_view, 4> kMethods = {
    method::kClusterBootstrap, method::kBca, method::kDeLong, method::kWilson};

// The stages of a run, in order; each is written in one transaction and recorded in `stages`
// when it commits, so a resumed run redoes only the stages that did not commit.
namespace stage {
inline constexpr std::string_view kPrepare = "prepare";      // params, episodes, channels
inline constexpr std::string_view kFit = "fit";              // fits, fitted_models, plant params
inline constexpr std::string_view kScore = "score";          // windows, scores, rollouts, tau
inline constexpr std::string_view kMetrics = "metrics";      // metrics
inline constexpr std::string_view kIntervals = "intervals";  // intervals, paired_tests
}  // namespace stage
inline constexpr std::array<std::string_view, 5> kStages = {
    stage::kPrepare, stage::kFit, stage::kScore, stage::kMetrics, stage::kIntervals};

// Subsets of the labeled rows a metric is computed on: every row ("pooled"), the nominal rows
// alone (the trigger's false-alarm rate, and the audit's reference rows), one family's positives
// or one (family, rho) cell's, each with every nominal row; and one predictor's predicted windows
// (the predicted-dynamics audit).
namespace subset {
inline constexpr std::string_view kPooled = "pooled";
inline constexpr std::string_view kNominal = "nominal";
inline constexpr std::string_view kFamilyPrefix = "family:";
inline constexpr std::string_view kCellPrefix = "cell:";
// The predicted-dynamics audit: one predictor's 'predicted' windows (windows.source).
inline constexpr std::string_view kPredictedPrefix = "predicted:";
}  // namespace subset
// Metric names beyond 'auc', 'ap', the counts and 'rate' (see the README's metrics table).
namespace metric {
// The operating-point metrics of the out-of-distribution literature (stats/metrics.h), perturbed
// rows positive: FPR at the first ROC point with TPR >= 0.95 (no interpolation), the largest TPR
// at FPR <= 0.05, AP with nominal rows retrieved and scores negated, AP itself, and the minimum
// over thresholds of (FPR + FNR) / 2.
inline constexpr std::string_view kFprAt95Tpr = "fpr_at_95tpr";
inline constexpr std::string_view kTprAt5Fpr = "tpr_at_5fpr";
inline constexpr std::string_view kAuprIn = "aupr_in";
inline constexpr std::string_view kAuprOut = "aupr_out";
inline constexpr std::string_view kDetectionError = "detection_error";
// The predicted-dynamics audit, on subsets 'nominal' and 'predicted:<source>': the fraction of
// rows whose score exceeds the channel's tau (tau_<channel>, the calibration quantile), the
// median and the linear 0.95 quantile of the scores, and the row count.
inline constexpr std::string_view kAboveTau = "above_tau";
inline constexpr std::string_view kMedian = "median";
inline constexpr std::string_view kQ95 = "q95";
inline constexpr std::string_view kRows = "n_rows";
// The audit with physics, for channels normalised by a calibrated tolerance (d_sim and its
// parts): the fraction of rows at most 1, within tolerance of the simulated physics.
inline constexpr std::string_view kRealisable = "realisable";
}  // namespace metric
inline constexpr std::array<std::string_view, 5> kOperatingPointMetrics = {
    metric::kFprAt95Tpr, metric::kTprAt5Fpr, metric::kAuprIn, metric::kAuprOut,
    metric::kDetectionError};

// "family:<name>"
std::string FamilySubset(std::string_view family);
// "cell:<family>:<rho>" with rho printed in its shortest round-trip form.
std::string CellSubset(std::string_view family, double rho);
// "predicted:<source>"
std::string PredictedSubset(std::string_view source);
// The shortest decimal text that parses back to the same double.
std::string ShortestDouble(double v);

// Creates the schema in an empty database, or upgrades an older one in place (in one
// transaction). Throws DbError for a file written by a newer pcid.
class Database;
void CreateOrUpgradeSchema(Database& db);
// The schema version a file records, without upgrading it: 0 for a file with no pcid schema.
// Throws DbError for an unreadable version.
int StoredSchemaVersion(Database& db);

// A random RFC 4122 version-4 UUID, e.g. "0b7c...-4...-a...-...".
std::string NewUuid();

// ' a ', ' b ' as SQL text for a CHECK (x IN (...)) clause.
template <std::size_t N>
std::string SqlList(const std::array<std::string_view, N>& names) {
  std::string out;
  for (std::size_t i = 0; i < N; ++i) {
    if (i) out.append(", ");
    out.push_back('\'');
    out.append(names[i]);
    out.push_back('\'');
  }
  return out;
}

}  // namespace pcid::db
