#include "db/queries.h"

#include <algorithm>
#include <cmath>

#include "db/schema.h"

namespace pcid::db {

std::vector<double> RolloutRmses(Database& db, std::int64_t run_id, const std::string& predictor) {
  Statement st =
      db.Prepare("SELECT rmse FROM rollouts WHERE run_id = ? AND predictor = ? ORDER BY window_id");
  st.Bind(1, run_id).Bind(2, predictor);
  std::vector<double> v;
  while (st.Step()) v.push_back(st.ColumnDouble(0));
  return v;
}

std::map<std::int64_t, std::int32_t> TestEpisodeIndex(Database& db, std::int64_t run_id) {
  Statement st = db.Prepare(
      "SELECT episode FROM episodes WHERE run_id = ? AND split = 'test' ORDER BY episode");
  st.Bind(1, run_id);
  std::map<std::int64_t, std::int32_t> index;
  while (st.Step()) {
    const auto next = static_cast<std::int32_t>(index.size());
    index[st.ColumnInt(0)] = next;
  }
  return index;
}

std::vector<std::string> PerturbedFamilies(Database& db, std::int64_t run_id) {
  Statement st = db.Prepare(
      "SELECT family FROM windows WHERE run_id = ? AND role = 'perturbed' GROUP BY family "
      "ORDER BY MIN(window_id)");
  st.Bind(1, run_id);
  std::vector<std::string> out;
  while (st.Step()) out.push_back(st.ColumnText(0));
  return out;
}

std::vector<double> PerturbedRhos(Database& db, std::int64_t run_id) {
  Statement st = db.Prepare(
      "SELECT DISTINCT rho FROM windows WHERE run_id = ? AND role = 'perturbed' ORDER BY rho");
  st.Bind(1, run_id);
  std::vector<double> out;
  while (st.Step()) out.push_back(st.ColumnDouble(0));
  return out;
}

std::optional<RunRow> ReadRun(Database& db, std::int64_t run_id) {
  Statement st = db.Prepare(
      "SELECT run_id, uuid, label, status, protocol, config, data_source, data_sha256, "
      "code_version, started_at, finished_at, error, model_path, host, heartbeat_at, seed, pid "
      "FROM runs WHERE run_id = ?");
  st.Bind(1, run_id);
  if (!st.Step()) return std::nullopt;
  RunRow r;
  r.run_id = st.ColumnInt(0);
  std::string* text[] = {&r.uuid,       &r.label,       &r.status,      &r.protocol,
                         &r.config,     &r.data_source, &r.data_sha256, &r.code_version,
                         &r.started_at, &r.finished_at, &r.error,       &r.model_path,
                         &r.host,       &r.heartbeat_at};
  for (int c = 0; c < 14; ++c) *text[c] = st.ColumnText(c + 1);
  r.seed = st.ColumnInt(15);
  r.pid = st.ColumnInt(16);
  return r;
}

std::vector<RunRow> ListRuns(Database& db) {
  std::vector<std::int64_t> ids;
  Statement st = db.Prepare("SELECT run_id FROM runs ORDER BY run_id");
  while (st.Step()) ids.push_back(st.ColumnInt(0));
  std::vector<RunRow> out;
  for (std::int64_t id : ids) out.push_back(*ReadRun(db, id));
  return out;
}

std::optional<std::int64_t> LatestCompleteRun(Database& db) {
  Statement st = db.Prepare("SELECT MAX(run_id) FROM runs WHERE status = ?");
  st.Bind(1, status::kComplete);
  if (!st.Step() || st.ColumnIsNull(0)) return std::nullopt;
  return st.ColumnInt(0);
}

std::vector<ChannelRow> RunChannels(Database& db, std::int64_t run_id) {
  Statement st = db.Prepare(
      "SELECT channel, position, label, definition, equation, table1_row, supports, "
      "does_not_establish, diagnostic_vector, is_binary, paper_auc, paper_ap, kind, direction, "
      "source_file, source_sha256, imported_at FROM channels WHERE run_id = ? ORDER BY position");
  st.Bind(1, run_id);
  std::vector<ChannelRow> out;
  while (st.Step()) {
    ChannelRow c;
    c.channel = st.ColumnText(0);
    c.position = st.ColumnInt(1);
    c.label = st.ColumnText(2);
    c.definition = st.ColumnText(3);
    c.equation = st.ColumnText(4);
    c.table1_row = st.ColumnText(5);
    c.supports = st.ColumnText(6);
    c.does_not_establish = st.ColumnText(7);
    c.diagnostic_vector = st.ColumnInt(8) != 0;
    c.binary = st.ColumnInt(9) != 0;
    if (!st.ColumnIsNull(10)) c.paper_auc = st.ColumnDouble(10);
    if (!st.ColumnIsNull(11)) c.paper_ap = st.ColumnDouble(11);
    c.kind = st.ColumnText(12);
    std::string* provenance[] = {&c.direction, &c.source_file, &c.source_sha256, &c.imported_at};
    for (int k = 0; k < 4; ++k) {
      if (!st.ColumnIsNull(13 + k)) *provenance[k] = st.ColumnText(13 + k);
    }
    out.push_back(std::move(c));
  }
  return out;
}

std::optional<double> Metric(Database& db, std::int64_t run_id, const std::string& channel,
                             const std::string& subset, std::string_view metric) {
  Statement st = db.Prepare(
      "SELECT value FROM metrics WHERE run_id = ? AND channel = ? AND subset = ? AND metric = ?");
  st.Bind(1, run_id).Bind(2, channel).Bind(3, subset).Bind(4, metric);
  if (!st.Step() || st.ColumnIsNull(0)) return std::nullopt;
  return st.ColumnDouble(0);
}

std::optional<double> Param(Database& db, std::int64_t run_id, const std::string& name) {
  Statement st = db.Prepare("SELECT value FROM run_params WHERE run_id = ? AND name = ?");
  st.Bind(1, run_id).Bind(2, name);
  if (!st.Step() || st.ColumnIsNull(0)) return std::nullopt;
  return st.ColumnDouble(0);
}

std::optional<std::string> TextParam(Database& db, std::int64_t run_id, const std::string& name) {
  Statement st = db.Prepare("SELECT text FROM run_params WHERE run_id = ? AND name = ?");
  st.Bind(1, run_id).Bind(2, name);
  if (!st.Step() || st.ColumnIsNull(0)) return std::nullopt;
  return st.ColumnText(0);
}

IntervalValue Interval(Database& db, std::int64_t run_id, const std::string& channel,
                       const std::string& subset, const std::string& metric,
                       const std::string& method) {
  Statement st = db.Prepare(
      "SELECT estimate, lower, upper, level, replicates FROM intervals WHERE run_id = ? AND "
      "channel = ? AND subset = ? AND metric = ? AND method = ? ORDER BY ABS(level - 0.95) "
      "LIMIT 1");
  st.Bind(1, run_id).Bind(2, channel).Bind(3, subset).Bind(4, metric).Bind(5, method);
  IntervalValue v;
  if (st.Step()) {
    if (!st.ColumnIsNull(0)) v.estimate = st.ColumnDouble(0);
    if (!st.ColumnIsNull(1)) v.lower = st.ColumnDouble(1);
    if (!st.ColumnIsNull(2)) v.upper = st.ColumnDouble(2);
    v.level = st.ColumnDouble(3);
    v.replicates = st.ColumnInt(4);
  }
  return v;
}

void SetRunData(Database& db, std::int64_t run_id, const std::string& source,
                const std::string& sha256) {
  db.Prepare("UPDATE runs SET data_source = ?, data_sha256 = ? WHERE run_id = ?")
      .Bind(1, source)
      .Bind(2, sha256)
      .Bind(3, run_id)
      .Run();
}

std::vector<std::pair<std::string, double>> LabeledValues(Database& db, std::int64_t run_id,
                                                          const std::string& channel) {
  Statement st = db.Prepare(
      "SELECT COALESCE(family, 'nominal'), value FROM labeled_scores WHERE run_id = ? AND "
      "channel = ? AND label IS NOT NULL");
  st.Bind(1, run_id).Bind(2, channel);
  std::vector<std::pair<std::string, double>> out;
  while (st.Step()) out.emplace_back(st.ColumnText(0), st.ColumnDouble(1));
  return out;
}

std::map<std::string, double> MetricBySubset(Database& db, std::int64_t run_id,
                                             const std::string& channel,
                                             const std::string& metric) {
  Statement st = db.Prepare(
      "SELECT subset, value FROM metrics WHERE run_id = ? AND channel = ? AND metric = ?");
  st.Bind(1, run_id).Bind(2, channel).Bind(3, metric);
  std::map<std::string, double> out;
  while (st.Step()) out[st.ColumnText(0)] = st.ColumnDouble(1);
  return out;
}

std::vector<PairedTestSummary> PairedTests(Database& db, std::int64_t run_id,
                                           const std::string& subset) {
  Statement st = db.Prepare(
      "SELECT channel_a, channel_b, p_value FROM paired_tests WHERE run_id = ? AND subset = ? "
      "ORDER BY channel_a, channel_b");
  st.Bind(1, run_id).Bind(2, subset);
  std::vector<PairedTestSummary> out;
  while (st.Step()) out.push_back({st.ColumnText(0), st.ColumnText(1), st.ColumnDouble(2)});
  return out;
}

std::vector<std::int64_t> CompleteRuns(Database& db) {
  Statement st = db.Prepare("SELECT run_id FROM runs WHERE status = ? ORDER BY run_id");
  st.Bind(1, status::kComplete);
  std::vector<std::int64_t> out;
  while (st.Step()) out.push_back(st.ColumnInt(0));
  return out;
}

std::vector<std::pair<std::string, std::vector<std::int64_t>>> CompleteRunsByLabel(Database& db) {
  Statement st =
      db.Prepare("SELECT COALESCE(label, ''), run_id FROM runs WHERE status = ? ORDER BY run_id");
  st.Bind(1, status::kComplete);
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> out;
  while (st.Step()) {
    const std::string label = st.ColumnText(0);
    auto it = std::find_if(out.begin(), out.end(), [&](const auto& g) { return g.first == label; });
    if (it == out.end()) it = out.insert(out.end(), {label, {}});
    it->second.push_back(st.ColumnInt(1));
  }
  return out;
}

std::vector<LabeledScore> LabeledScores(Database& db, std::int64_t run_id,
                                        const std::string& channel) {
  Statement st = db.Prepare(
      "SELECT role, COALESCE(family, ''), COALESCE(rho, 0), COALESCE(base_window_id, 0), "
      "episode, value FROM labeled_scores WHERE run_id = ? AND channel = ? AND label IS NOT NULL "
      "ORDER BY window_id");
  st.Bind(1, run_id).Bind(2, channel);
  std::vector<LabeledScore> out;
  while (st.Step()) {
    out.push_back({st.ColumnText(0), st.ColumnText(1), st.ColumnDouble(2), st.ColumnInt(3),
                   st.ColumnInt(4), st.ColumnDouble(5)});
  }
  return out;
}

}  // namespace pcid::db
