#include "db/schema.h"

#include <charconv>
#include <cstring>
#include <fstream>
#include <random>
#include <stdexcept>

#include "db/database.h"

namespace pcid::db {

namespace {

// The tables of schema version 2. `windows` and `rollouts` are also what a version 1 file's
// tables are rebuilt into.
std::string WindowsTable(const std::string& name) {
  return "CREATE TABLE " + name +
         "(\n"
         "  window_id INTEGER PRIMARY KEY,\n"
         "  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,\n"
         "  role TEXT NOT NULL CHECK (role IN (" +
         SqlList(kRoles) +
         ")),\n"
         "  episode INTEGER NOT NULL,\n"
         "  start INTEGER NOT NULL,\n"
         "  family TEXT,\n"
         "  rho REAL,\n"
         "  base_window_id INTEGER REFERENCES windows(window_id),\n"
         "  states TEXT NOT NULL,\n"
         "  commands TEXT NOT NULL,\n"
         "  source TEXT,\n"
         "  FOREIGN KEY (run_id, episode) REFERENCES episodes(run_id, episode));\n";
}

std::string EpisodesTable(const std::string& name) {
  return "CREATE TABLE " + name +
         "(\n"
         "  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,\n"
         "  episode INTEGER NOT NULL,\n"
         "  split TEXT NOT NULL CHECK (split IN (" +
         SqlList(kSplits) +
         ")),\n"
         "  frames INTEGER NOT NULL,\n"
         "  PRIMARY KEY (run_id, episode));\n";
}

std::string RolloutsTable(const std::string& name) {
  return "CREATE TABLE " + name +
         "(\n"
         "  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,\n"
         "  predictor TEXT NOT NULL,\n"
         "  window_id INTEGER NOT NULL REFERENCES windows(window_id) ON DELETE CASCADE,\n"
         "  rmse REAL,\n"
         "  PRIMARY KEY (run_id, predictor, window_id));\n";
}

const char* kLabeledScoresView = R"sql(
-- Every score row beside what its window is; label is 1 for perturbed rows, 0 for nominal test
-- rows and NULL for every other role.
CREATE VIEW labeled_scores AS
  SELECT w.run_id, w.window_id, w.role, w.episode, w.start, w.family, w.rho, w.base_window_id,
         w.source, s.channel, s.value,
         CASE w.role WHEN @PERTURBED@ THEN 1 WHEN @NOMINAL@ THEN 0 END AS label
  FROM scores s JOIN windows w USING (window_id);
)sql";

// Tables new in version 2, and the indexes of both versions.
const char* kVersion2Additions = R"sql(
CREATE TABLE IF NOT EXISTS channels(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  channel TEXT NOT NULL,
  position INTEGER NOT NULL,
  kind TEXT,
  label TEXT,
  definition TEXT,
  equation TEXT,
  table1_row TEXT,
  supports TEXT,
  does_not_establish TEXT,
  diagnostic_vector INTEGER,
  is_binary INTEGER,
  paper_auc REAL,
  paper_ap REAL,
  PRIMARY KEY (run_id, channel));

CREATE TABLE IF NOT EXISTS stages(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  stage TEXT NOT NULL,
  finished_at TEXT,
  PRIMARY KEY (run_id, stage));

CREATE TABLE IF NOT EXISTS fitted_models(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  predictor TEXT NOT NULL,
  member INTEGER NOT NULL,
  architecture TEXT NOT NULL,
  theta BLOB NOT NULL,
  PRIMARY KEY (run_id, predictor, member));

CREATE UNIQUE INDEX IF NOT EXISTS runs_by_uuid ON runs(uuid);
CREATE INDEX IF NOT EXISTS windows_by_run_role ON windows(run_id, role);
CREATE INDEX IF NOT EXISTS scores_by_channel ON scores(channel);
)sql";

// Tables new in version 3: checks of a simulator against recorded episodes (`pcid replay`; a
// replay is not a run: it fits and scores nothing), and the simulated states of a few windows. Each
// row is one named deviation quantity of one episode (the simulator defines the names, e.g. PushT's
// pusher_px, block_px, block_rad).
const char* kVersion3Additions = R"sql(
CREATE TABLE IF NOT EXISTS replays(
  replay_id INTEGER PRIMARY KEY,
  simulator TEXT NOT NULL,
  initial_state TEXT,
  data_source TEXT,
  data_sha256 TEXT,
  code_version TEXT,
  created_at TEXT);

CREATE TABLE IF NOT EXISTS replay_deviations(
  replay_id INTEGER NOT NULL REFERENCES replays(replay_id) ON DELETE CASCADE,
  episode INTEGER NOT NULL,
  quantity TEXT NOT NULL,
  frames INTEGER NOT NULL,
  max_deviation REAL NOT NULL,
  tolerance REAL NOT NULL,
  first_exceeding_frame INTEGER,
  PRIMARY KEY (replay_id, episode, quantity));

-- d_sim's simulation of a few windows of a run (the report draws them beside their proposals):
-- the K + 1 states the physics reached under the window's commands, in data units, as JSON rows.
CREATE TABLE IF NOT EXISTS simulated_windows(
  window_id INTEGER PRIMARY KEY REFERENCES windows(window_id) ON DELETE CASCADE,
  states TEXT NOT NULL);
)sql";

// The tables of schema version 2; @NAME@ stands for a vocabulary list or a shared table.
const char* kVersion2Tables = R"sql(
CREATE TABLE runs(
  run_id INTEGER PRIMARY KEY,
  status TEXT NOT NULL CHECK (status IN (@STATUSES@)),
  protocol TEXT NOT NULL CHECK (protocol IN (@PROTOCOLS@)),
  seed INTEGER NOT NULL,
  config TEXT NOT NULL,
  data_source TEXT,
  data_sha256 TEXT,
  code_version TEXT,
  started_at TEXT,
  finished_at TEXT,
  error TEXT,
  model_path TEXT,
  uuid TEXT,
  label TEXT,
  host TEXT,
  pid INTEGER,
  heartbeat_at TEXT);

CREATE TABLE run_params(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  value REAL,
  text TEXT,
  PRIMARY KEY (run_id, name));

@EPISODES@@WINDOWS@
CREATE TABLE scores(
  window_id INTEGER NOT NULL REFERENCES windows(window_id) ON DELETE CASCADE,
  channel TEXT NOT NULL,
  value REAL,
  PRIMARY KEY (window_id, channel)) WITHOUT ROWID;

CREATE TABLE metrics(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  channel TEXT NOT NULL,
  subset TEXT NOT NULL,
  metric TEXT NOT NULL,
  value REAL,
  PRIMARY KEY (run_id, channel, subset, metric));

CREATE TABLE fits(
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
@ROLLOUTS@
CREATE TABLE intervals(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  channel TEXT NOT NULL,
  subset TEXT NOT NULL,
  metric TEXT NOT NULL,
  method TEXT NOT NULL CHECK (method IN (@METHODS@)),
  level REAL NOT NULL,
  estimate REAL,
  lower REAL,
  upper REAL,
  replicates INTEGER,
  seed INTEGER,
  PRIMARY KEY (run_id, channel, subset, metric, method, level));

CREATE TABLE paired_tests(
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
)sql";

// `sql` with each @NAME@ of the vocabulary replaced by its SQL text: the CHECK lists and the
// names the views compare with, so that the schema spells no name of db/vocabulary.h itself.
std::string Filled(std::string sql) {
  const std::pair<const char*, std::string> fills[] = {
      {"@STATUSES@", SqlList(kStatuses)},
      {"@PROTOCOLS@", SqlList(kProtocols)},
      {"@METHODS@", SqlList(kMethods)},
      {"@PURPOSES@", SqlList(kPurposes)},
      {"@PERTURBED@", SqlList(std::array{role::kPerturbed})},
      {"@NOMINAL@", SqlList(std::array{role::kNominal})},
      {"@EPISODES@", EpisodesTable("episodes")},
      {"@WINDOWS@", WindowsTable("windows")},
      {"@ROLLOUTS@", RolloutsTable("rollouts")}};
  for (const auto& [name, text] : fills) {
    for (std::size_t at = sql.find(name); at != std::string::npos; at = sql.find(name, at)) {
      sql.replace(at, std::strlen(name), text);
      at += text.size();
    }
  }
  return sql;
}

std::string Version2Schema() {
  return Filled(kVersion2Tables) + Filled(kLabeledScoresView) + kVersion2Additions;
}

std::string Version3Schema() { return Version2Schema() + kVersion3Additions; }

// Version 3 -> 4: where an imported channel came from (NULL for pcid's own channels).
// direction: 'higher' or 'lower', which values the file marked anomalous (the scores are stored
// oriented so that higher is anomalous, negated for 'lower').
constexpr const char* kVersion4Columns[] = {"direction TEXT", "source_file TEXT",
                                            "source_sha256 TEXT", "imported_at TEXT"};

// Version 4 -> 5: the closed-loop protocol's tables (eval/closed_loop/episode.h defines the
// quantities). Its episodes are rows of `episodes` too (split 'closed_loop'), so that each
// proposal is a window of its episode like any other.
const char* kVersion5Tables = R"sql(
CREATE TABLE IF NOT EXISTS closed_loop_episodes(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  episode INTEGER NOT NULL,
  purpose TEXT NOT NULL CHECK (purpose IN (@PURPOSES@)),
  shift TEXT NOT NULL,
  level REAL NOT NULL,
  onset_step INTEGER,
  seed INTEGER NOT NULL,
  policy TEXT NOT NULL,
  success INTEGER NOT NULL,
  steps INTEGER NOT NULL,
  final_coverage REAL NOT NULL,
  PRIMARY KEY (run_id, episode),
  FOREIGN KEY (run_id, episode) REFERENCES episodes(run_id, episode));

-- One row per closed-loop proposal (windows.role = 'closed_loop', windows.start = step): the
-- states the executed prefix produced (JSON rows, data units: the true state, then one per
-- executed command), their largest position deviation from the predicted states in px, and
-- whether that stayed within the run's tolerance delta.
CREATE TABLE IF NOT EXISTS closed_loop_proposals(
  window_id INTEGER PRIMARY KEY REFERENCES windows(window_id) ON DELETE CASCADE,
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  episode INTEGER NOT NULL,
  step INTEGER NOT NULL,
  executed TEXT NOT NULL,
  deviation REAL NOT NULL,
  realised INTEGER NOT NULL,
  FOREIGN KEY (run_id, episode) REFERENCES closed_loop_episodes(run_id, episode));

-- Every closed-loop score row beside its proposal and episode; label is 1 for a proposal the
-- world did not realise.
CREATE VIEW IF NOT EXISTS closed_loop_scores AS
  SELECT p.run_id, p.window_id, p.episode, p.step, e.purpose, e.shift, e.level, e.onset_step,
         e.success, p.deviation, p.realised, 1 - p.realised AS label, s.channel, s.value
  FROM closed_loop_proposals p JOIN closed_loop_episodes e USING (run_id, episode)
       JOIN scores s USING (window_id);
)sql";

std::string Version5Additions() { return Filled(kVersion5Tables); }

// Version 6's score layout. A run's score channels are numbered in score_channels (0, 1, ... in
// the order they were first written, which for pcid's channels is the catalogue's), and each
// value is keyed (run, channel number, window) in score_values: a channel's rows are one
// contiguous range, so a channel added later (pcid import-scores) is appended as one range
// instead of being threaded between every window's rows, and a channel's scores are read in
// window order. `scores` is the view with the names of before (window_id, channel, value).
// score_values.window_id is not declared a foreign key: SQLite would scan score_values
// for every deleted window, having no index on it; the rows go with their run (through
// score_channels), and the windows they name are written by the same writers in the same
// transaction.
const char* kVersion6Scores = R"sql(
CREATE TABLE score_channels(
  run_id INTEGER NOT NULL REFERENCES runs(run_id) ON DELETE CASCADE,
  channel_no INTEGER NOT NULL,
  channel TEXT NOT NULL,
  PRIMARY KEY (run_id, channel_no),
  UNIQUE (run_id, channel));

CREATE TABLE score_values(
  run_id INTEGER NOT NULL,
  channel_no INTEGER NOT NULL,
  window_id INTEGER NOT NULL,
  value REAL,
  PRIMARY KEY (run_id, channel_no, window_id),
  FOREIGN KEY (run_id, channel_no) REFERENCES score_channels(run_id, channel_no)
    ON DELETE CASCADE) WITHOUT ROWID;
)sql";

// The views over the scores of version 6, with version 5's columns, so that queries written
// against them read the same. CROSS JOIN keeps score_values innermost in every plan, probed with
// its whole key: `scores` by channel reads one range, and by window alone probes the key once per
// channel, where SQLite, knowing no table sizes, would otherwise scan score_values for every
// window; labeled_scores walks the run's windows (their role in the index) as version 5 did.
const char* kVersion6Views = R"sql(
-- Every score row by its names: the window, the channel, the value (higher is anomalous).
CREATE VIEW scores AS
  SELECT v.window_id AS window_id, c.channel AS channel, v.value AS value
  FROM score_channels c CROSS JOIN score_values v
       ON v.run_id = c.run_id AND v.channel_no = c.channel_no;

-- Every score row beside what its window is; label is 1 for perturbed rows, 0 for nominal test
-- rows and NULL for every other role.
CREATE VIEW labeled_scores AS
  SELECT w.run_id, w.window_id, w.role, w.episode, w.start, w.family, w.rho, w.base_window_id,
         w.source, c.channel, v.value,
         CASE w.role WHEN @PERTURBED@ THEN 1 WHEN @NOMINAL@ THEN 0 END AS label
  FROM windows w JOIN score_channels c ON c.run_id = w.run_id
       CROSS JOIN score_values v
       ON v.run_id = c.run_id AND v.channel_no = c.channel_no AND v.window_id = w.window_id;

-- Every closed-loop score row beside its proposal and episode; label is 1 for a proposal the
-- world did not realise.
CREATE VIEW closed_loop_scores AS
  SELECT p.run_id, p.window_id, p.episode, p.step, e.purpose, e.shift, e.level, e.onset_step,
         e.success, p.deviation, p.realised, 1 - p.realised AS label, c.channel, v.value
  FROM closed_loop_proposals p JOIN closed_loop_episodes e USING (run_id, episode)
       JOIN score_channels c ON c.run_id = p.run_id
       CROSS JOIN score_values v
       ON v.run_id = c.run_id AND v.channel_no = c.channel_no AND v.window_id = p.window_id;
)sql";

// Version 5 -> 6: the scores table becomes score_channels + score_values and the view `scores`.
// Channels are numbered per run by their catalogue position (then name, for a channel the
// catalogue lacks); a score row whose window is gone is dropped.
void UpgradeFrom5(Database& db) {
  db.Exec(kVersion6Scores);
  db.Exec(
      "INSERT INTO score_channels(run_id, channel_no, channel) "
      "SELECT run_id, ROW_NUMBER() OVER (PARTITION BY run_id ORDER BY c.position IS NULL, "
      "c.position, channel) - 1, channel FROM (SELECT DISTINCT w.run_id, s.channel FROM scores s "
      "JOIN windows w USING (window_id)) LEFT JOIN channels c USING (run_id, channel)");
  db.Exec(
      "INSERT INTO score_values(run_id, channel_no, window_id, value) "
      "SELECT w.run_id, c.channel_no, s.window_id, s.value FROM scores s "
      "JOIN windows w USING (window_id) JOIN score_channels c ON c.run_id = w.run_id AND "
      "c.channel = s.channel ORDER BY 1, 2, 3");
  db.Exec(
      "DROP VIEW IF EXISTS labeled_scores; DROP VIEW IF EXISTS closed_loop_scores; DROP TABLE "
      "scores");
  db.Exec(Filled(kVersion6Views));
}

// Version 6 -> 7: each closed-loop episode's highest coverage (Diffusion Policy's score and
// Sentinel's success rule read it) and the T's x and y scales it ran with (drawn per episode by
// the block_scale_uniform and block_scale_xy shifts; the level for block_scale; NULL otherwise).
// NULL for the episodes of an older pcid.
void UpgradeFrom6(Database& db) {
  for (const char* column : {"max_coverage REAL", "scale_x REAL", "scale_y REAL"}) {
    const std::string name(column, std::strchr(column, ' '));
    Statement has =
        db.Prepare("SELECT 1 FROM pragma_table_info('closed_loop_episodes') WHERE name = ?");
    has.Bind(1, name);
    if (!has.Step()) db.Exec(std::string("ALTER TABLE closed_loop_episodes ADD COLUMN ") + column);
  }
}

// Rebuilds `table` under the current CHECK lists (made by `create`), keeping every row; foreign
// keys must be off.
void Rebuild(Database& db, const std::string& table,
             std::string (*create)(const std::string& name)) {
  db.Exec(create(table + "_rebuilt"));
  db.Exec("INSERT INTO " + table + "_rebuilt SELECT * FROM " + table);
  db.Exec("DROP TABLE " + table);
  db.Exec("ALTER TABLE " + table + "_rebuilt RENAME TO " + table);
}

// Version 4 -> 5: windows and episodes rebuilt for the new role and split, new tables.
void UpgradeFrom4(Database& db) {
  db.Exec("DROP VIEW IF EXISTS labeled_scores");
  Rebuild(db, "episodes", EpisodesTable);
  Rebuild(db, "windows", WindowsTable);
  db.Exec(Filled(kLabeledScoresView));
  db.Exec(kVersion2Additions);  // the indexes on windows again
  db.Exec(Version5Additions());
}

// Adds each version-4 column the channels table lacks.
void AddVersion4Columns(Database& db) {
  for (const char* column : kVersion4Columns) {
    const std::string name(column, std::strchr(column, ' '));
    Statement has = db.Prepare("SELECT 1 FROM pragma_table_info('channels') WHERE name = ?");
    has.Bind(1, name);
    if (!has.Step()) db.Exec(std::string("ALTER TABLE channels ADD COLUMN ") + column);
  }
}

// Version 1 -> 2: new run columns (every existing run gets a UUID), windows rebuilt with the new
// role and the source column, rollouts rebuilt without the predictor list, new tables. Run with
// foreign keys off, as SQLite's table-rebuild procedure asks.
void UpgradeFrom1(Database& db) {
  for (const char* column :
       {"uuid TEXT", "label TEXT", "host TEXT", "pid INTEGER", "heartbeat_at TEXT"}) {
    db.Exec(std::string("ALTER TABLE runs ADD COLUMN ") + column);
  }
  db.Exec("ALTER TABLE run_params ADD COLUMN text TEXT");
  {
    Statement ids = db.Prepare("SELECT run_id FROM runs ORDER BY run_id");
    Statement set = db.Prepare("UPDATE runs SET uuid = ? WHERE run_id = ?");
    while (ids.Step()) set.Bind(1, NewUuid()).Bind(2, ids.ColumnInt(0)).Run();
  }
  db.Exec("DROP VIEW IF EXISTS labeled_scores");
  db.Exec(WindowsTable("windows_v2"));
  db.Exec(
      "INSERT INTO windows_v2(window_id, run_id, role, episode, start, family, rho, "
      "base_window_id, states, commands) SELECT window_id, run_id, role, episode, start, family, "
      "rho, base_window_id, states, commands FROM windows");
  db.Exec("DROP TABLE windows");
  db.Exec("ALTER TABLE windows_v2 RENAME TO windows");
  db.Exec(RolloutsTable("rollouts_v2"));
  db.Exec("INSERT INTO rollouts_v2 SELECT run_id, predictor, window_id, rmse FROM rollouts");
  db.Exec("DROP TABLE rollouts");
  db.Exec("ALTER TABLE rollouts_v2 RENAME TO rollouts");
  db.Exec(Filled(kLabeledScoresView));
  db.Exec(kVersion2Additions);
}

// 0 for an empty database. Reads only, so opening a current file takes no write lock.
int StoredVersion(Database& db) {
  Statement table =
      db.Prepare("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'schema_info'");
  if (!table.Step()) return 0;
  Statement get = db.Prepare("SELECT value FROM schema_info WHERE key = 'schema_version'");
  if (!get.Step()) return 0;
  const std::string text = get.ColumnText(0);
  int version = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), version);
  if (ec != std::errc() || ptr != text.data() + text.size() || version < 1) {
    throw DbError("database '" + db.path() + "': unreadable schema version '" + text + "'");
  }
  return version;
}

void SetVersion(Database& db) {
  db.Exec("CREATE TABLE IF NOT EXISTS schema_info(key TEXT PRIMARY KEY, value TEXT NOT NULL)");
  db.Prepare("INSERT OR REPLACE INTO schema_info(key, value) VALUES ('schema_version', ?)")
      .Bind(1, std::to_string(kSchemaVersion))
      .Run();
}

}  // namespace

int StoredSchemaVersion(Database& db) { return StoredVersion(db); }

void CreateOrUpgradeSchema(Database& db) {
  if (StoredVersion(db) == kSchemaVersion) return;
  {
    SqlTransaction tx(db);
    const int found = StoredVersion(db);  // again, under the write lock
    if (found == kSchemaVersion) return;
    if (found > kSchemaVersion) {
      throw DbError("database '" + db.path() + "' has schema version " + std::to_string(found) +
                    ", newer than this pcid understands (" + std::to_string(kSchemaVersion) + ")");
    }
    if (found == 0) {
      db.Exec(Version3Schema());
      AddVersion4Columns(db);
      db.Exec(Version5Additions());
      UpgradeFrom5(db);
      UpgradeFrom6(db);
      SetVersion(db);
      tx.Commit();
      return;
    }
  }
  // An upgrade rebuilds tables that other tables reference: foreign keys off meanwhile (the
  // pragma has no effect inside a transaction), checked again before the commit.
  db.Exec("PRAGMA foreign_keys=OFF");
  try {
    SqlTransaction tx(db);
    const int found = StoredVersion(db);
    if (found == 1) UpgradeFrom1(db);
    if (found <= 2) db.Exec(kVersion3Additions);  // version 2 -> 3: new tables only
    if (found <= 3) AddVersion4Columns(db);       // version 3 -> 4: new columns only
    if (found <= 4) UpgradeFrom4(db);
    if (found <= 5) UpgradeFrom5(db);
    if (found <= 6) UpgradeFrom6(db);
    if (db.Prepare("PRAGMA foreign_key_check").Step()) {
      throw DbError("database '" + db.path() + "': foreign keys broken by the schema upgrade");
    }
    SetVersion(db);
    tx.Commit();
  } catch (...) {
    db.Exec("PRAGMA foreign_keys=ON");
    throw;
  }
  db.Exec("PRAGMA foreign_keys=ON");
}

std::string NewUuid() {
  unsigned char b[16];
  std::ifstream urandom("/dev/urandom", std::ios::binary);
  if (!urandom.read(reinterpret_cast<char*>(b), sizeof b)) {
    std::random_device rd;
    for (unsigned char& c : b) c = static_cast<unsigned char>(rd());
  }
  b[6] = static_cast<unsigned char>((b[6] & 0x0f) | 0x40);  // version 4
  b[8] = static_cast<unsigned char>((b[8] & 0x3f) | 0x80);  // RFC 4122 variant
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (int i = 0; i < 16; ++i) {
    if (i == 4 || i == 6 || i == 8 || i == 10) out += '-';
    out += hex[b[i] >> 4];
    out += hex[b[i] & 15];
  }
  return out;
}

}  // namespace pcid::db
