// The results database's schema: a version 1 file (pcid 0.1) is upgraded in place, keeping every
// row; a file from a newer pcid is refused; the vocabulary's CHECK constraints hold.
#include "db/schema.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "db/closed_loop_rows.h"
#include "db/database.h"
#include "db/dump.h"
#include "db/queries.h"
#include "db/results_store.h"
#include "db/run_lifecycle.h"
#include "tests/common/test_util.h"

namespace pcid::db {
namespace {

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::int64_t Count(Database& d, const std::string& sql) {
  Statement st = d.Prepare(sql);
  EXPECT_TRUE(st.Step()) << sql;
  return st.ColumnInt(0);
}

// A version 1 file with one run of each kind of row.
void WriteVersion1(const std::string& path) {
  Database d(path);
  d.Exec(ReadAll(std::string(PCID_SOURCE_DIR) + "/tests/fixtures/schema_v1.sql"));
  d.Exec(
      "INSERT INTO schema_info VALUES ('schema_version', '1');"
      "INSERT INTO runs(run_id, status, protocol, seed, config) VALUES (1, 'complete', 'rerun', 7, "
      "'seed = 7');"
      "INSERT INTO run_params VALUES (1, 'c_sr', 0.25);"
      "INSERT INTO episodes VALUES (1, 3, 'test', 40);"
      "INSERT INTO windows VALUES (10, 1, 'base', 3, 2, NULL, NULL, NULL, '[[0,0]]', '[[1,1]]');"
      "INSERT INTO windows VALUES (11, 1, 'perturbed', 3, 2, 'pulse', 0.5, 10, '[[0,1]]', "
      "'[[1,1]]');"
      "INSERT INTO windows VALUES (12, 1, 'rollout', 3, 4, NULL, NULL, NULL, '[[0,0]]', '[[1,1]]');"
      "INSERT INTO scores VALUES (11, 'd_rms', 0.125);"
      "INSERT INTO rollouts VALUES (1, 'ensemble', 12, 0.01);"
      "INSERT INTO metrics VALUES (1, 'd_rms', 'pooled', 'auc', 0.9);");
}

TEST(Schema, Version1FilesAreUpgradedInPlaceKeepingEveryRow) {
  const std::string path = testing::MakeTempDir("pcid-schema") + "/v1.sqlite";
  WriteVersion1(path);
  std::string before;
  {
    Database d(path);
    before = DumpRun(d, 1);
  }
  ResultsStore store(path);  // upgrades
  Database& d = internal::Connection(store);
  EXPECT_EQ(Count(d, "SELECT value FROM schema_info WHERE key = 'schema_version'"),
            db::kSchemaVersion);
  // Every stored row is still there, unchanged.
  EXPECT_EQ(DumpRun(d, 1), before);
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM labeled_scores WHERE label = 1"), 1);
  // New columns and tables work; the run got a UUID.
  EXPECT_EQ(ReadRun(store, 1)->uuid.size(), 36u);
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM windows WHERE source IS NULL"), 3);
  db::MarkStage(store, 1, "score");
  EXPECT_EQ(db::Stages(store, 1).count("score"), 1u);
  store.SetTextParam(1, "trigger_score", "d_max");
  EXPECT_EQ(*store.TextParam(1, "trigger_score"), "d_max");
  store.InsertRollout(1, "variable", 12, 0.5);  // the predictor list is open in version 2
  // Foreign keys still hold across the rebuilt tables.
  EXPECT_THROW(d.Exec("INSERT INTO score_values VALUES (1, 99, 11, 1.0)"), DbError);
  d.Exec("DELETE FROM runs WHERE run_id = 1");
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM windows"), 0);
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM score_values"), 0);
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM score_channels"), 0);
  // Opening again is a no-op.
  ResultsStore again(path);
  EXPECT_EQ(Count(internal::Connection(again),
                  "SELECT value FROM schema_info WHERE key = 'schema_version'"),
            db::kSchemaVersion);
}

// Turns a current file's score_channels and score_values back into version 5's scores table
// (keyed by window, then channel); foreign keys off and legacy_alter_table on.
void WriteVersion5Scores(Database& d) {
  d.Exec(
      "CREATE TABLE scores_v5(window_id INTEGER NOT NULL REFERENCES windows(window_id) ON DELETE "
      "CASCADE, channel TEXT NOT NULL, value REAL, PRIMARY KEY (window_id, channel)) WITHOUT "
      "ROWID; INSERT INTO scores_v5 SELECT window_id, channel, value FROM scores; DROP VIEW "
      "scores; DROP TABLE score_values; DROP TABLE score_channels; ALTER TABLE scores_v5 RENAME "
      "TO scores; CREATE INDEX scores_by_channel ON scores(channel);"
      "DROP VIEW labeled_scores; DROP VIEW closed_loop_scores;"
      "CREATE VIEW labeled_scores AS SELECT w.run_id, w.window_id, w.role, w.episode, w.start, "
      "w.family, w.rho, w.base_window_id, w.source, s.channel, s.value, CASE w.role WHEN "
      "'perturbed' THEN 1 WHEN 'nominal' THEN 0 END AS label FROM scores s JOIN windows w USING "
      "(window_id);"
      "CREATE VIEW closed_loop_scores AS SELECT p.run_id, p.window_id, p.episode, p.step, "
      "e.purpose, e.shift, e.level, e.onset_step, e.success, p.deviation, p.realised, 1 - "
      "p.realised AS label, s.channel, s.value FROM closed_loop_proposals p JOIN "
      "closed_loop_episodes e USING (run_id, episode) JOIN scores s USING (window_id);");
}

TEST(Schema, Version2FilesGetTheReplayTables) {
  const std::string path = testing::MakeTempDir("pcid-schema-v2") + "/v2.sqlite";
  {
    ResultsStore store(path);
    internal::Connection(store).Exec("PRAGMA foreign_keys=OFF; PRAGMA legacy_alter_table=ON");
    WriteVersion5Scores(internal::Connection(store));
    internal::Connection(store).Exec(
        "DROP TABLE replay_deviations; DROP TABLE replays;"
        "UPDATE schema_info SET value = '2' WHERE key = 'schema_version'");
  }
  ResultsStore store(path);  // upgrades 2 -> the current version
  EXPECT_EQ(Count(internal::Connection(store),
                  "SELECT value FROM schema_info WHERE key = 'schema_version'"),
            db::kSchemaVersion);
  EXPECT_EQ(Count(internal::Connection(store),
                  "SELECT COUNT(*) FROM sqlite_master WHERE name IN ('replays', "
                  "'replay_deviations')"),
            2);
}

TEST(Schema, Version3FilesGetTheImportProvenanceColumns) {
  const std::string path = testing::MakeTempDir("pcid-schema-v3") + "/v3.sqlite";
  {
    ResultsStore store(path);
    internal::Connection(store).Exec("PRAGMA foreign_keys=OFF; PRAGMA legacy_alter_table=ON");
    WriteVersion5Scores(internal::Connection(store));
    internal::Connection(store).Exec(
        "ALTER TABLE channels DROP COLUMN direction; ALTER TABLE channels DROP COLUMN "
        "source_file; ALTER TABLE channels DROP COLUMN source_sha256; ALTER TABLE channels DROP "
        "COLUMN imported_at; UPDATE schema_info SET value = '3' WHERE key = 'schema_version'");
  }
  ResultsStore store(path);  // upgrades 3 -> the current version
  EXPECT_EQ(Count(internal::Connection(store),
                  "SELECT value FROM schema_info WHERE key = 'schema_version'"),
            db::kSchemaVersion);
  EXPECT_EQ(Count(internal::Connection(store),
                  "SELECT COUNT(*) FROM pragma_table_info('channels') WHERE name IN "
                  "('direction', 'source_file', 'source_sha256', 'imported_at')"),
            4);
}

// The table's CREATE statement with `drop` taken out of it.
std::string CreateWithout(Database& d, const std::string& table, const std::string& drop) {
  Statement st = d.Prepare("SELECT sql FROM sqlite_master WHERE type = 'table' AND name = ?");
  st.Bind(1, table);
  EXPECT_TRUE(st.Step());
  std::string sql = st.ColumnText(0);
  const std::size_t at = sql.find(drop);
  EXPECT_NE(at, std::string::npos) << sql;
  sql.erase(at, drop.size());
  return sql;
}

// A version 4 file: windows and episodes whose CHECK lists lack 'closed_loop', no closed-loop
// tables; rows of each kind in it.
void WriteVersion4(const std::string& path) {
  {
    ResultsStore store(path);
    RunInfo info;
    info.protocol = "fixed";
    info.config = "seed = 1";
    const std::int64_t run = db::BeginRun(store, info);
    store.InsertEpisode(run, 3, "test", 40);
    WindowRow w;
    w.run_id = run;
    w.role = std::string(role::kNominal);
    w.episode = 3;
    w.states_json = w.commands_json = "[[1]]";
    store.InsertScore(run, store.ScoreChannel(run, "d_rms"), store.InsertWindow(w), 0.5);
  }
  Database d(path);
  d.Exec("PRAGMA foreign_keys=OFF");
  d.Exec("PRAGMA legacy_alter_table=ON");  // the renames leave other tables' references alone
  WriteVersion5Scores(d);
  const std::string episodes = CreateWithout(d, "episodes", ", 'closed_loop'");
  const std::string windows = CreateWithout(d, "windows", ", 'closed_loop'");
  d.Exec(
      "DROP VIEW closed_loop_scores; DROP TABLE closed_loop_proposals; DROP TABLE "
      "closed_loop_episodes; DROP VIEW labeled_scores;"
      "ALTER TABLE episodes RENAME TO e_old; ALTER TABLE windows RENAME TO w_old;");
  d.Exec(episodes + ";" + windows + ";");
  d.Exec(
      "INSERT INTO episodes SELECT * FROM e_old; INSERT INTO windows SELECT * FROM w_old;"
      "DROP TABLE e_old; DROP TABLE w_old;"
      "UPDATE schema_info SET value = '4' WHERE key = 'schema_version'");
}

TEST(Schema, Version4FilesGetTheClosedLoopRoleSplitAndTables) {
  const std::string path = testing::MakeTempDir("pcid-schema-v4") + "/v4.sqlite";
  WriteVersion4(path);
  {
    Database d(path);
    EXPECT_THROW(d.Exec("INSERT INTO episodes VALUES (1, 9, 'closed_loop', 5)"), DbError);
  }
  ResultsStore store(path);  // upgrades 4 -> the current version
  Database& d = internal::Connection(store);
  EXPECT_EQ(Count(d, "SELECT value FROM schema_info WHERE key = 'schema_version'"),
            db::kSchemaVersion);
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM labeled_scores WHERE label = 0 AND value = 0.5"), 1);
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM pragma_foreign_key_check"), 0);
  store.InsertEpisode(1, 9, std::string(split::kClosedLoop), 5);
  d.Exec(
      "INSERT INTO closed_loop_episodes VALUES (1, 9, 'test', 'none', 1.0, NULL, 42, "
      "'nearest_chunk', 1, 4, 0.97, 0.97, NULL, NULL)");
  WindowRow w;
  w.run_id = 1;
  w.role = std::string(role::kClosedLoop);
  w.episode = 9;
  w.states_json = w.commands_json = "[[1]]";
  const std::int64_t id = store.InsertWindow(w);
  store.InsertScore(1, store.ScoreChannel(1, "d_rms"), id, 2.0);
  d.Prepare("INSERT INTO closed_loop_proposals VALUES (?, 1, 9, 0, '[[1]]', 20.0, 0)")
      .Bind(1, id)
      .Run();
  EXPECT_EQ(Count(d, "SELECT label FROM closed_loop_scores WHERE channel = 'd_rms'"), 1);
  w.role = "sideways";
  EXPECT_THROW(store.InsertWindow(w), DbError);  // the rebuilt CHECK still holds
  EXPECT_THROW(store.InsertEpisode(1, 10, "holdout", 5), DbError);
}

// A version 5 file with two runs whose channels were written out of their catalogue order, one
// channel the catalogue lacks, and a score row whose window is gone; returns the runs' dumps.
std::string WriteVersion5(const std::string& path) {
  std::string before;
  {
    ResultsStore store(path);
    for (int r = 0; r < 2; ++r) {
      RunInfo info;
      info.protocol = "fixed";
      info.config = "seed = 1";
      const std::int64_t run = db::BeginRun(store, info);
      store.InsertEpisode(run, 0, "test", 40);
      for (const char* ch : {"u", "d_rms"}) {
        ChannelRow c;
        c.channel = ch;
        c.position = std::string(ch) == "u" ? 1 : 0;
        c.kind = "score";
        store.InsertChannel(run, c);
      }
      for (int k = 0; k < 3; ++k) {
        WindowRow w;
        w.run_id = run;
        w.role = std::string(role::kNominal);
        w.states_json = w.commands_json = "[[1]]";
        const std::int64_t id = store.InsertWindow(w);
        for (const char* ch : {"u", "mine", "d_rms"}) {
          store.InsertScore(run, store.ScoreChannel(run, ch), id, 10.0 * r + k + ch[0] / 256.0);
        }
      }
    }
    Database& d = internal::Connection(store);
    d.Exec("PRAGMA foreign_keys=OFF");
    d.Exec("PRAGMA legacy_alter_table=ON");
    WriteVersion5Scores(d);
    d.Exec(
        "INSERT INTO scores VALUES (999, 'u', 1.0);"  // an orphan: its window is gone
        "UPDATE schema_info SET value = '5' WHERE key = 'schema_version'");
    before = DumpRun(d, 1) + DumpRun(d, 2);
  }
  return before;
}

TEST(Schema, Version5FilesGetTheScoreLayoutKeepingEveryScoreRow) {
  const std::string path = testing::MakeTempDir("pcid-schema-v5") + "/v5.sqlite";
  const std::string before = WriteVersion5(path);
  ResultsStore store(path);  // upgrades 5 -> the current version
  Database& d = internal::Connection(store);
  EXPECT_EQ(Count(d, "SELECT value FROM schema_info WHERE key = 'schema_version'"),
            db::kSchemaVersion);
  EXPECT_EQ(DumpRun(d, 1) + DumpRun(d, 2), before);
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM score_values"), 18);  // the orphan is dropped
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM pragma_foreign_key_check"), 0);
  // Numbered by catalogue position, then name for a channel the catalogue lacks.
  Statement no = d.Prepare(
      "SELECT group_concat(channel, ' ') FROM (SELECT channel FROM "
      "score_channels WHERE run_id = 2 ORDER BY channel_no)");
  ASSERT_TRUE(no.Step());
  EXPECT_EQ(no.ColumnText(0), "d_rms u mine");
  EXPECT_EQ(store.Channels(2), (std::vector<std::string>{"d_rms", "mine", "u"}));
  ASSERT_EQ(store.Scores(2, "mine", {"nominal"}).size(), 3u);
  EXPECT_EQ(store.Scores(2, "mine", {"nominal"})[2].value, 12.0 + 'm' / 256.0);
  // A new channel gets the run's next number; deleting a run takes its scores.
  EXPECT_EQ(store.ScoreChannel(2, "new"), 3);
  EXPECT_EQ(store.ScoreChannel(1, "d_rms"), 0);
  d.Exec("DELETE FROM runs WHERE run_id = 1");
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM score_values"), 9);
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM labeled_scores WHERE run_id = 2"), 9);
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM scores"), 9);
}

// Version 6 -> 7: closed-loop episodes gain their highest coverage and the T's scales, NULL for
// the rows already there; the new columns are written and read back.
TEST(Schema, Version6FilesGetTheEpisodesCoverageAndScales) {
  const std::string path = testing::MakeTempDir("pcid-schema-v6") + "/v6.sqlite";
  std::int64_t run = 0;
  {
    ResultsStore store(path);
    RunInfo info;
    info.protocol = "fixed";
    info.config = "seed = 1";
    run = db::BeginRun(store, info);
    store.InsertEpisode(run, 7, std::string(split::kClosedLoop), 10);
    ClosedLoopEpisodeRow old{7,
                             std::string(purpose::kTest),
                             "none",
                             1.0,
                             std::nullopt,
                             3,
                             "p",
                             true,
                             9,
                             0.97,
                             std::nullopt,
                             std::nullopt,
                             std::nullopt};
    ClosedLoopWriter(store, run).InsertEpisode(old);
    internal::Connection(store).Exec(
        "ALTER TABLE closed_loop_episodes DROP COLUMN max_coverage; ALTER TABLE "
        "closed_loop_episodes DROP COLUMN scale_x; ALTER TABLE closed_loop_episodes DROP COLUMN "
        "scale_y; UPDATE schema_info SET value = '6' WHERE key = 'schema_version'");
  }
  ResultsStore store(path);
  EXPECT_EQ(Count(internal::Connection(store),
                  "SELECT value FROM schema_info WHERE key = 'schema_version'"),
            db::kSchemaVersion);
  store.InsertEpisode(run, 8, std::string(split::kClosedLoop), 10);
  const ClosedLoopEpisodeRow row{8,
                                 std::string(purpose::kTest),
                                 "block_scale_xy",
                                 2.0,
                                 std::nullopt,
                                 4,
                                 "p",
                                 false,
                                 300,
                                 0.5,
                                 0.875,
                                 1.25,
                                 1.5};
  ClosedLoopWriter(store, run).InsertEpisode(row);
  const std::vector<ClosedLoopEpisodeRow> back = ClosedLoopEpisodes(store, run);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_FALSE(back[0].max_coverage || back[0].scale_x || back[0].scale_y);
  EXPECT_EQ(back[0].final_coverage, 0.97);
  EXPECT_EQ(back[1].max_coverage, 0.875);
  EXPECT_EQ(back[1].scale_x, 1.25);
  EXPECT_EQ(back[1].scale_y, 1.5);
}

TEST(Schema, RefusesNewerFilesAndCheckedVocabulary) {
  const std::string dir = testing::MakeTempDir("pcid-schema-new");
  {
    ResultsStore store(dir + "/a.sqlite");
    RunInfo info;
    info.protocol = "fixed";
    info.config = "";
    const std::int64_t run = db::BeginRun(store, info);
    WindowRow w;
    w.run_id = run;
    w.role = "sideways";
    w.states_json = w.commands_json = "[]";
    store.InsertEpisode(run, 0, "test", 40);
    EXPECT_THROW(store.InsertWindow(w), DbError);  // role not in the vocabulary
    w.role = std::string(role::kPredicted);
    w.source = "direct";
    EXPECT_GT(store.InsertWindow(w), 0);
    EXPECT_THROW(store.InsertEpisode(run, 1, "holdout", 40), DbError);
    internal::Connection(store).Exec(
        "UPDATE schema_info SET value = '9' WHERE key = 'schema_version'");
  }
  try {
    ResultsStore store(dir + "/a.sqlite");
    ADD_FAILURE() << "a version 9 file was opened";
  } catch (const DbError& e) {
    EXPECT_NE(std::string(e.what()).find("schema version 9, newer than this pcid"),
              std::string::npos);
  }
  EXPECT_EQ(CellSubset("pulse", 0.5), "cell:pulse:0.5");
  EXPECT_EQ(FamilySubset("shift"), "family:shift");
  EXPECT_EQ(SqlList(kSplits), "'train', 'calibration', 'test', 'closed_loop'");
}

// A channel stored in one statement holds exactly the rows one InsertScore per window gives,
// appended after other channels or replacing in the middle; the function behind it is not a
// table a query can read, and mismatched arrays are refused before anything is written.
TEST(Schema, InsertScoresEqualsOneInsertPerWindow) {
  ResultsStore store(testing::MakeTempDir("pcid-insert-scores") + "/s.sqlite");
  Database& d = internal::Connection(store);
  RunInfo info;
  info.protocol = "fixed";
  info.config = "seed = 1";
  const std::int64_t run = db::BeginRun(store, info);
  store.InsertEpisode(run, 0, "test", 40);
  std::vector<std::int64_t> ids;
  std::vector<double> values;
  for (int k = 0; k < 500; ++k) {
    WindowRow w;
    w.run_id = run;
    w.role = std::string(role::kNominal);
    w.states_json = w.commands_json = "[[1]]";
    ids.push_back(store.InsertWindow(w));
    values.push_back(k % 7 == 0 ? 0.0 : 1.0 / (k + 1));  // inexact doubles, and zeros
  }
  const std::int64_t one = store.ScoreChannel(run, "one_by_one");
  for (std::size_t i = 0; i < ids.size(); ++i) store.InsertScore(run, one, ids[i], values[i]);
  const std::int64_t bulk = store.ScoreChannel(run, "bulk");
  store.InsertScores(run, bulk, ids, values);
  const std::string differ =
      "SELECT COUNT(*) FROM score_values a JOIN score_values b USING (run_id, window_id) "
      "WHERE a.channel_no = " +
      std::to_string(one) + " AND b.channel_no = " + std::to_string(bulk) +
      " AND (a.value IS NOT b.value OR CAST(a.value AS TEXT) IS NOT "
      "CAST(b.value AS TEXT))";
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM scores WHERE channel = 'bulk'"), 500);
  EXPECT_EQ(Count(d, differ), 0);
  std::vector<double> halves(values.size(), 0.5);
  store.InsertScores(run, one, ids, halves);  // the first channel, in the middle: replaced
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM scores WHERE channel = 'one_by_one' AND value = 0.5"),
            500);
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM score_values"), 1000);
  EXPECT_THROW(d.Exec("SELECT * FROM pcid_score_column"), DbError);
  EXPECT_THROW(store.InsertScores(run, bulk, ids, std::vector<double>(3, 1.0)), DbError);
  EXPECT_EQ(Count(d, "SELECT COUNT(*) FROM score_values"), 1000);
}

}  // namespace
}  // namespace pcid::db
