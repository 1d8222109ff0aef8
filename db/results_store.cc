#include "db/results_store.h"

#include <chrono>
#include <ctime>

namespace pcid::db {
namespace {

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS schema_info(
  key TEXT PRIMARY KEY,
  value TEXT NOT NULL);

CREATE TABLE IF NOT EXISTS runs(
  run_id INTEGER PRIMARY KEY,
  status TEXT NOT NULL CHECK (status IN ('running', 'complete', 'failed')),
  protocol TEXT NOT NULL CHECK (protocol IN ('fixed', 'rerun')),
  seed INTEGER NOT NULL,
  config TEXT NOT NULL,
  data_source TEXT,
  data_sha256 TEXT,
  code_version TEXT,
  started_at TEXT,
  finished_at TEXT,
  error TEXT,
  model_path TEXT);

CREATE TABLE IF NOT EXISTS run_params(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  value REAL,
  PRIMARY KEY (run_id, name));

CREATE TABLE IF NOT EXISTS episodes(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  episode INTEGER NOT NULL,
  split TEXT NOT NULL CHECK (split IN ('train', 'calibration', 'test')),
  frames INTEGER NOT NULL,
  PRIMARY KEY (run_id, episode));

CREATE TABLE IF NOT EXISTS windows(
  window_id INTEGER PRIMARY KEY,
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  role TEXT NOT NULL CHECK (role IN ('calibration', 'spread_calibration', 'nominal', 'perturbed',
                                     'base', 'rollout')),
  episode INTEGER NOT NULL,
  start INTEGER NOT NULL,
  family TEXT,
  rho REAL,
  base_window_id INTEGER REFERENCES windows(window_id),
  states TEXT NOT NULL,
  commands TEXT NOT NULL,
  FOREIGN KEY (run_id, episode) REFERENCES episodes(run_id, episode));
CREATE INDEX IF NOT EXISTS windows_by_run_role ON windows(run_id, role);

CREATE TABLE IF NOT EXISTS scores(
  window_id INTEGER NOT NULL REFERENCES windows(window_id) ON DELETE CASCADE,
  channel TEXT NOT NULL,
  value REAL,
  PRIMARY KEY (window_id, channel)) WITHOUT ROWID;
CREATE INDEX IF NOT EXISTS scores_by_channel ON scores(channel);

CREATE TABLE IF NOT EXISTS metrics(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  channel TEXT NOT NULL,
  subset TEXT NOT NULL,
  metric TEXT NOT NULL,
  value REAL,
  PRIMARY KEY (run_id, channel, subset, metric));

CREATE TABLE IF NOT EXISTS fits(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  predictor TEXT NOT NULL,
  member INTEGER NOT NULL,
  minimizer TEXT,
  iterations INTEGER,
  initial_cost REAL,
  final_cost REAL,
  termination TEXT,
  seconds REAL,
  num_residuals INTEGER,
  num_parameters INTEGER,
  message TEXT,
  PRIMARY KEY (run_id, predictor, member));

CREATE TABLE IF NOT EXISTS rollouts(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  predictor TEXT NOT NULL CHECK (predictor IN ('ensemble', 'history', 'direct')),
  window_id INTEGER NOT NULL REFERENCES windows(window_id) ON DELETE CASCADE,
  rmse REAL,
  PRIMARY KEY (run_id, predictor, window_id));

CREATE TABLE IF NOT EXISTS intervals(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  channel TEXT NOT NULL,
  subset TEXT NOT NULL,
  metric TEXT NOT NULL,
  method TEXT NOT NULL CHECK (method IN ('cluster_bootstrap', 'bca', 'delong', 'wilson')),
  level REAL NOT NULL,
  estimate REAL,
  lower REAL,
  upper REAL,
  replicates INTEGER,
  seed INTEGER,
  PRIMARY KEY (run_id, channel, subset, metric, method, level));

CREATE TABLE IF NOT EXISTS paired_tests(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  channel_a TEXT NOT NULL,
  channel_b TEXT NOT NULL,
  subset TEXT NOT NULL,
  method TEXT NOT NULL,
  auc_a REAL,
  auc_b REAL,
  difference REAL,
  variance REAL,
  z REAL,
  p_value REAL,
  PRIMARY KEY (run_id, channel_a, channel_b, subset, method));

-- Every score row beside what its window is; label is 1 for perturbed rows, 0 for nominal test
-- rows and NULL for calibration and base rows.
CREATE VIEW IF NOT EXISTS labeled_scores AS
  SELECT w.run_id, w.window_id, w.role, w.episode, w.start, w.family, w.rho, w.base_window_id,
         s.channel, s.value,
         CASE w.role WHEN 'perturbed' THEN 1 WHEN 'nominal' THEN 0 END AS label
  FROM scores s JOIN windows w USING (window_id);
)sql";

}  // namespace

struct ResultsStore::Prepared {
  explicit Prepared(Database& db)
      : fit(db.Prepare(
            "INSERT OR REPLACE INTO fits(run_id, predictor, member, minimizer, iterations, "
            "initial_cost, final_cost, termination, seconds, num_residuals, num_parameters, "
            "message) VALUES (?,?,?,?,?,?,?,?,?,?,?,?)")),
        rollout(db.Prepare("INSERT OR REPLACE INTO rollouts(run_id, predictor, window_id, rmse) "
                           "VALUES (?,?,?,?)")),
        interval(db.Prepare(
            "INSERT OR REPLACE INTO intervals(run_id, channel, subset, metric, method, level, "
            "estimate, lower, upper, replicates, seed) VALUES (?,?,?,?,?,?,?,?,?,?,?)")),
        paired(db.Prepare(
            "INSERT OR REPLACE INTO paired_tests(run_id, channel_a, channel_b, subset, method, "
            "auc_a, auc_b, difference, variance, z, p_value) VALUES (?,?,?,?,?,?,?,?,?,?,?)")),
        param(db.Prepare("INSERT OR REPLACE INTO run_params(run_id, name, value) VALUES (?,?,?)")),
        episode(
            db.Prepare("INSERT INTO episodes(run_id, episode, split, frames) VALUES (?,?,?,?)")),
        window(db.Prepare("INSERT INTO windows(run_id, role, episode, start, family, rho, "
                          "base_window_id, states, "
                          "commands) VALUES (?,?,?,?,?,?,?,?,?)")),
        score(
            db.Prepare("INSERT OR REPLACE INTO scores(window_id, channel, value) VALUES (?,?,?)")),
        metric(db.Prepare("INSERT OR REPLACE INTO metrics(run_id, channel, subset, metric, value) "
                          "VALUES (?,?,?,?,?)")) {}
  Statement fit, rollout, interval, paired, param, episode, window, score, metric;
};

std::string UtcNow() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

ResultsStore::ResultsStore(const std::string& path) : db_(path) {
  db_.Exec(kSchema);
  {
    Statement get = db_.Prepare("SELECT value FROM schema_info WHERE key = 'schema_version'");
    if (get.Step()) {
      const int found = std::stoi(get.ColumnText(0));
      if (found > kSchemaVersion) {
        throw DbError("database '" + path + "' has schema version " + std::to_string(found) +
                      ", newer than this pcid understands (" + std::to_string(kSchemaVersion) +
                      ")");
      }
    } else {
      db_.Prepare("INSERT INTO schema_info(key, value) VALUES ('schema_version', ?)")
          .Bind(1, std::to_string(kSchemaVersion))
          .Run();
    }
  }
  prepared_ = std::make_unique<Prepared>(db_);
}

ResultsStore::~ResultsStore() = default;

std::int64_t ResultsStore::BeginRun(const RunInfo& info) {
  Statement st = db_.Prepare(
      "INSERT INTO runs(status, protocol, seed, config, data_source, data_sha256, code_version, "
      "started_at) VALUES ('running',?,?,?,?,?,?,?)");
  st.Bind(1, info.protocol)
      .Bind(2, info.seed)
      .Bind(3, info.config)
      .Bind(4, info.data_source)
      .Bind(5, info.data_sha256)
      .Bind(6, info.code_version)
      .Bind(7, UtcNow());
  st.Run();
  return db_.LastInsertRowId();
}

void ResultsStore::FinishRun(std::int64_t run_id, bool complete, const std::string& error) {
  Statement st =
      db_.Prepare("UPDATE runs SET status = ?, finished_at = ?, error = ? WHERE run_id = ?");
  st.Bind(1, complete ? "complete" : "failed").Bind(2, UtcNow());
  if (error.empty()) {
    st.BindNull(3);
  } else {
    st.Bind(3, error);
  }
  st.Bind(4, run_id).Run();
}

void ResultsStore::SetParam(std::int64_t run_id, const std::string& name, double value) {
  prepared_->param.Bind(1, run_id).Bind(2, name).Bind(3, value).Run();
}

void ResultsStore::InsertEpisode(std::int64_t run_id, std::int64_t episode,
                                 const std::string& split, std::int64_t frames) {
  prepared_->episode.Bind(1, run_id).Bind(2, episode).Bind(3, split).Bind(4, frames).Run();
}

std::int64_t ResultsStore::InsertWindow(const WindowRow& row) {
  Statement& st = prepared_->window;
  st.Bind(1, row.run_id)
      .Bind(2, row.role)
      .Bind(3, row.episode)
      .Bind(4, row.start)
      .Bind(5, row.family)
      .Bind(6, row.rho)
      .Bind(7, row.base_window_id)
      .Bind(8, row.states_json)
      .Bind(9, row.commands_json);
  st.Run();
  return db_.LastInsertRowId();
}

void ResultsStore::InsertScore(std::int64_t window_id, const std::string& channel, double value) {
  prepared_->score.Bind(1, window_id).Bind(2, channel).Bind(3, value).Run();
}

void ResultsStore::InsertMetric(std::int64_t run_id, const std::string& channel,
                                const std::string& subset, const std::string& metric,
                                double value) {
  prepared_->metric.Bind(1, run_id).Bind(2, channel).Bind(3, subset).Bind(4, metric).Bind(5, value);
  prepared_->metric.Run();
}

void ResultsStore::InsertFit(const FitRow& f) {
  prepared_->fit.Bind(1, f.run_id)
      .Bind(2, f.predictor)
      .Bind(3, f.member)
      .Bind(4, f.minimizer)
      .Bind(5, f.iterations)
      .Bind(6, f.initial_cost)
      .Bind(7, f.final_cost)
      .Bind(8, f.termination)
      .Bind(9, f.seconds)
      .Bind(10, f.num_residuals)
      .Bind(11, f.num_parameters)
      .Bind(12, f.message);
  prepared_->fit.Run();
}

void ResultsStore::InsertRollout(std::int64_t run_id, const std::string& predictor,
                                 std::int64_t window_id, double rmse) {
  prepared_->rollout.Bind(1, run_id).Bind(2, predictor).Bind(3, window_id).Bind(4, rmse).Run();
}

void ResultsStore::InsertInterval(const IntervalRow& r) {
  Statement& st = prepared_->interval;
  st.Bind(1, r.run_id)
      .Bind(2, r.channel)
      .Bind(3, r.subset)
      .Bind(4, r.metric)
      .Bind(5, r.method)
      .Bind(6, r.level)
      .Bind(7, r.estimate)
      .Bind(8, r.lower)
      .Bind(9, r.upper)
      .Bind(10, r.replicates)
      .Bind(11, r.seed);
  st.Run();
}

void ResultsStore::InsertPairedTest(const PairedTestRow& r) {
  Statement& st = prepared_->paired;
  st.Bind(1, r.run_id)
      .Bind(2, r.channel_a)
      .Bind(3, r.channel_b)
      .Bind(4, r.subset)
      .Bind(5, r.method)
      .Bind(6, r.auc_a)
      .Bind(7, r.auc_b)
      .Bind(8, r.difference)
      .Bind(9, r.variance)
      .Bind(10, r.z)
      .Bind(11, r.p_value);
  st.Run();
}

void ResultsStore::SetModelPath(std::int64_t run_id, const std::string& path) {
  db_.Prepare("UPDATE runs SET model_path = ? WHERE run_id = ?")
      .Bind(1, path)
      .Bind(2, run_id)
      .Run();
}

std::optional<double> ResultsStore::Param(std::int64_t run_id, const std::string& name) {
  Statement st = db_.Prepare("SELECT value FROM run_params WHERE run_id = ? AND name = ?");
  st.Bind(1, run_id).Bind(2, name);
  if (!st.Step()) return std::nullopt;
  return st.ColumnDouble(0);
}

std::vector<std::string> ResultsStore::Channels(std::int64_t run_id) {
  Statement st = db_.Prepare(
      "SELECT DISTINCT s.channel FROM scores s JOIN windows w USING (window_id) "
      "WHERE w.run_id = ? ORDER BY s.channel");
  st.Bind(1, run_id);
  std::vector<std::string> out;
  while (st.Step()) out.push_back(st.ColumnText(0));
  return out;
}

std::vector<ScoreRow> ResultsStore::Scores(std::int64_t run_id, const std::string& channel,
                                           const std::vector<std::string>& roles) {
  std::string sql =
      "SELECT w.window_id, w.role, w.episode, w.family, w.rho, s.value FROM windows w "
      "JOIN scores s USING (window_id) WHERE w.run_id = ? AND s.channel = ? AND w.role IN (";
  for (std::size_t i = 0; i < roles.size(); ++i) sql += (i ? ",?" : "?");
  sql += ") ORDER BY w.window_id";
  Statement st = db_.Prepare(sql);
  st.Bind(1, run_id).Bind(2, channel);
  for (std::size_t i = 0; i < roles.size(); ++i) st.Bind(static_cast<int>(3 + i), roles[i]);
  std::vector<ScoreRow> out;
  while (st.Step()) {
    ScoreRow r;
    r.window_id = st.ColumnInt(0);
    r.role = st.ColumnText(1);
    r.episode = st.ColumnInt(2);
    if (!st.ColumnIsNull(3)) r.family = st.ColumnText(3);
    if (!st.ColumnIsNull(4)) r.rho = st.ColumnDouble(4);
    r.value = st.ColumnDouble(5);
    out.push_back(std::move(r));
  }
  return out;
}

std::string ResultsStore::RunStatus(std::int64_t run_id) {
  Statement st = db_.Prepare("SELECT status FROM runs WHERE run_id = ?");
  st.Bind(1, run_id);
  if (!st.Step()) return "";
  return st.ColumnText(0);
}

}  // namespace pcid::db
