#include "db/results_store.h"

#include <bit>
#include <cstring>

#include "db/queries.h"
#include "db/score_column.h"

namespace pcid::db {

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
        window(
            db.Prepare("INSERT INTO windows(run_id, role, episode, start, family, rho, "
                       "base_window_id, states, commands, source) VALUES (?,?,?,?,?,?,?,?,?,?)")),
        score(
            db.Prepare("INSERT OR REPLACE INTO score_values(run_id, channel_no, window_id, value) "
                       "VALUES (?,?,?,?)")),
        scores(db.Prepare(
            "INSERT OR REPLACE INTO score_values(run_id, channel_no, window_id, value) SELECT ?1, "
            "?2, window_id, value FROM pcid_score_column(?3)")),
        score_channel(
            db.Prepare("SELECT channel_no FROM score_channels WHERE run_id = ? AND channel = ?")),
        new_score_channel(db.Prepare(
            "INSERT INTO score_channels(run_id, channel_no, channel) SELECT ?1, "
            "COALESCE(MAX(channel_no) + 1, 0), ?2 FROM score_channels WHERE run_id = ?1")),
        metric(db.Prepare("INSERT OR REPLACE INTO metrics(run_id, channel, subset, metric, value) "
                          "VALUES (?,?,?,?,?)")),
        fitted(db.Prepare("INSERT OR REPLACE INTO fitted_models(run_id, predictor, member, "
                          "architecture, theta) VALUES (?,?,?,?,?)")),
        channel(db.Prepare(
            "INSERT OR REPLACE INTO channels(run_id, channel, position, kind, label, definition, "
            "equation, table1_row, supports, does_not_establish, diagnostic_vector, is_binary, "
            "paper_auc, paper_ap, direction, source_file, source_sha256, imported_at) VALUES "
            "(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)")) {}
  Statement fit, rollout, interval, paired, param, episode, window, score, scores, score_channel,
      new_score_channel, metric, fitted, channel;
};

ResultsStore::ResultsStore(const std::string& path) : db_(path) {
  CreateOrUpgradeSchema(db_);
  RegisterScoreColumn(db_.handle());
  prepared_ = std::make_unique<Prepared>(db_);
}

ResultsStore::~ResultsStore() = default;

void ResultsStore::SetParam(std::int64_t run_id, const std::string& name, double value) {
  prepared_->param.Bind(1, run_id).Bind(2, name).Bind(3, value).Run();
}

void ResultsStore::SetTextParam(std::int64_t run_id, const std::string& name,
                                const std::string& text) {
  db_.Prepare("INSERT OR REPLACE INTO run_params(run_id, name, value, text) VALUES (?,?,NULL,?)")
      .Bind(1, run_id)
      .Bind(2, name)
      .Bind(3, text)
      .Run();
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
      .Bind(9, row.commands_json)
      .Bind(10, row.source);
  st.Run();
  few_windows_.clear();  // the counts behind Scores' plan have changed
  return db_.LastInsertRowId();
}

std::int64_t ResultsStore::ScoreChannel(std::int64_t run_id, const std::string& channel) {
  Statement& find = prepared_->score_channel;
  find.Bind(1, run_id).Bind(2, channel);
  if (!find.Step()) {
    find.Reset();
    prepared_->new_score_channel.Bind(1, run_id).Bind(2, channel).Run();
    find.Bind(1, run_id).Bind(2, channel);
    if (!find.Step()) throw DbError("score channel '" + channel + "' was not made");
  }
  const std::int64_t no = find.ColumnInt(0);
  find.Reset();
  return no;
}

void ResultsStore::InsertScore(std::int64_t run_id, std::int64_t channel_no, std::int64_t window_id,
                               double value) {
  prepared_->score.Bind(1, run_id).Bind(2, channel_no).Bind(3, window_id).Bind(4, value).Run();
}

void ResultsStore::InsertScores(std::int64_t run_id, std::int64_t channel_no,
                                std::span<const std::int64_t> window_ids,
                                std::span<const double> values) {
  if (window_ids.size() != values.size()) {
    throw DbError("InsertScores: " + std::to_string(values.size()) + " values for " +
                  std::to_string(window_ids.size()) + " windows");
  }
  const ScoreColumn column{window_ids.data(), values.data(), values.size()};
  Statement& st = prepared_->scores;
  st.Bind(1, run_id).Bind(2, channel_no);
  BindScoreColumn(st.handle(), 3, &column);
  st.Run();
  st.BindNull(3);  // the arrays are the caller's: nothing keeps a pointer to them
}

void ResultsStore::InsertMetric(std::int64_t run_id, const std::string& channel,
                                const std::string& subset, std::string_view metric, double value) {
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

void ResultsStore::InsertFittedModel(std::int64_t run_id, const FittedModelRow& row) {
  static_assert(std::endian::native == std::endian::little, "theta is stored little-endian");
  prepared_->fitted.Bind(1, run_id)
      .Bind(2, row.predictor)
      .Bind(3, row.member)
      .Bind(4, row.architecture)
      .BindBlob(5, row.theta.data(), row.theta.size() * sizeof(double));
  prepared_->fitted.Run();
}

void ResultsStore::InsertSimulatedWindow(std::int64_t window_id, const std::string& states_json) {
  db_.Prepare("INSERT OR REPLACE INTO simulated_windows(window_id, states) VALUES (?,?)")
      .Bind(1, window_id)
      .Bind(2, states_json)
      .Run();
}

void ResultsStore::InsertChannel(std::int64_t run_id, const ChannelRow& c) {
  prepared_->channel.Bind(1, run_id)
      .Bind(2, c.channel)
      .Bind(3, c.position)
      .Bind(4, c.kind)
      .Bind(5, c.label)
      .Bind(6, c.definition)
      .Bind(7, c.equation)
      .Bind(8, c.table1_row)
      .Bind(9, c.supports)
      .Bind(10, c.does_not_establish)
      .Bind(11, c.diagnostic_vector ? 1 : 0)
      .Bind(12, c.binary ? 1 : 0)
      .Bind(13, c.paper_auc)
      .Bind(14, c.paper_ap);
  // NULL, not '', for pcid's own channels.
  const std::string* provenance[] = {&c.direction, &c.source_file, &c.source_sha256,
                                     &c.imported_at};
  for (int k = 0; k < 4; ++k) {
    if (provenance[k]->empty()) {
      prepared_->channel.BindNull(15 + k);
    } else {
      prepared_->channel.Bind(15 + k, *provenance[k]);
    }
  }
  prepared_->channel.Run();
}

std::vector<FittedModelRow> ResultsStore::FittedModels(std::int64_t run_id) {
  Statement st = db_.Prepare(
      "SELECT predictor, member, architecture, theta FROM fitted_models WHERE run_id = ? "
      "ORDER BY predictor, member");
  st.Bind(1, run_id);
  std::vector<FittedModelRow> out;
  while (st.Step()) {
    FittedModelRow r{st.ColumnText(0), st.ColumnInt(1), st.ColumnText(2), {}};
    const std::string_view blob = st.ColumnBlob(3);
    r.theta.resize(blob.size() / sizeof(double));
    if (!blob.empty()) std::memcpy(r.theta.data(), blob.data(), r.theta.size() * sizeof(double));
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<FitRow> ResultsStore::Fits(std::int64_t run_id) {
  Statement st = db_.Prepare(
      "SELECT predictor, member, minimizer, iterations, initial_cost, final_cost, termination, "
      "seconds, num_residuals, num_parameters, message FROM fits WHERE run_id = ? "
      "ORDER BY predictor, member");
  st.Bind(1, run_id);
  std::vector<FitRow> out;
  while (st.Step()) {
    out.push_back({run_id, st.ColumnText(0), st.ColumnInt(1), st.ColumnText(2), st.ColumnInt(3),
                   st.ColumnDouble(4), st.ColumnDouble(5), st.ColumnText(6), st.ColumnDouble(7),
                   st.ColumnInt(8), st.ColumnInt(9), st.ColumnText(10)});
  }
  return out;
}

std::optional<RunRow> ResultsStore::Run(std::int64_t run_id) { return ReadRun(db_, run_id); }

void ResultsStore::SetModelPath(std::int64_t run_id, const std::string& path) {
  db_.Prepare("UPDATE runs SET model_path = ? WHERE run_id = ?")
      .Bind(1, path)
      .Bind(2, run_id)
      .Run();
}

std::optional<double> ResultsStore::Param(std::int64_t run_id, const std::string& name) {
  return db::Param(db_, run_id, name);
}

std::optional<std::string> ResultsStore::TextParam(std::int64_t run_id, const std::string& name) {
  return db::TextParam(db_, run_id, name);
}

std::vector<std::string> ResultsStore::Channels(std::int64_t run_id) {
  Statement st = db_.Prepare(
      "SELECT c.channel FROM score_channels c WHERE c.run_id = ? AND EXISTS (SELECT 1 FROM "
      "score_values v WHERE v.run_id = c.run_id AND v.channel_no = c.channel_no) ORDER BY "
      "c.channel");
  st.Bind(1, run_id);
  std::vector<std::string> out;
  while (st.Step()) out.push_back(st.ColumnText(0));
  return out;
}

namespace {

// "?3, ?4, ..." for n roles.
std::string RoleMarks(std::size_t n) {
  std::string marks;
  for (std::size_t i = 0; i < n; ++i) marks += (i ? ", ?" : "?") + std::to_string(3 + i);
  return marks;
}

void BindRoles(Statement& st, const std::vector<std::string>& roles) {
  for (std::size_t i = 0; i < roles.size(); ++i) st.Bind(static_cast<int>(3 + i), roles[i]);
}

}  // namespace

bool ResultsStore::FewWindows(std::int64_t run_id, const std::vector<std::string>& roles) {
  std::string key = std::to_string(run_id);
  for (const std::string& r : roles) key += "," + r;
  const auto known = few_windows_.find(key);
  if (known != few_windows_.end()) return known->second;
  Statement count =
      db_.Prepare("SELECT (SELECT COUNT(*) FROM windows WHERE run_id = ?1 AND role IN (" +
                  RoleMarks(roles.size()) + ")), (SELECT COUNT(*) FROM windows WHERE run_id = ?1)");
  count.Bind(1, run_id);
  BindRoles(count, roles);
  count.Step();
  const bool few = 4 * count.ColumnInt(0) < count.ColumnInt(1);
  few_windows_.emplace(std::move(key), few);
  return few;
}

std::vector<ScoreRow> ResultsStore::Scores(std::int64_t run_id, const std::string& channel,
                                           const std::vector<std::string>& roles) {
  // Two plans for one result: the channel's range of score_values with each window looked up,
  // or, when the roles hold few of the run's windows (calibration windows: 1 %), those windows
  // from the role index with each score probed. SQLite, knowing no table sizes, cannot tell.
  const std::string channel_no =
      "(SELECT channel_no FROM score_channels WHERE run_id = ?1 AND channel = ?2)";
  const bool few = FewWindows(run_id, roles);
  const std::string select =
      "SELECT w.window_id, w.role, w.episode, w.family, w.rho, v.value, "
      "w.source FROM ";
  Statement st = db_.Prepare(
      few ? select +
                "windows w CROSS JOIN score_values v ON v.run_id = w.run_id AND v.channel_no = " +
                channel_no + " AND v.window_id = w.window_id WHERE w.run_id = ?1 AND w.role IN (" +
                RoleMarks(roles.size()) + ") ORDER BY w.window_id"
          : select +
                "score_values v JOIN windows w USING (window_id) WHERE v.run_id = ?1 AND "
                "v.channel_no = " +
                channel_no + " AND w.role IN (" + RoleMarks(roles.size()) +
                ") ORDER BY v.window_id");
  st.Bind(1, run_id).Bind(2, channel);
  BindRoles(st, roles);
  std::vector<ScoreRow> out;
  while (st.Step()) {
    ScoreRow r;
    r.window_id = st.ColumnInt(0);
    r.role = st.ColumnText(1);
    r.episode = st.ColumnInt(2);
    if (!st.ColumnIsNull(3)) r.family = st.ColumnText(3);
    if (!st.ColumnIsNull(4)) r.rho = st.ColumnDouble(4);
    r.value = st.ColumnDouble(5);
    if (!st.ColumnIsNull(6)) r.source = st.ColumnText(6);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace pcid::db
