#include "db/dump.h"

#include <charconv>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "db/database.h"

namespace pcid::db {
namespace {

struct Section {
  const char* table;
  const char* sql;  // one parameter: the run id; ORDER BY gives the fixed row order
  std::set<int> window_columns =
      {};  // columns holding a window id, printed as the window's ordinal
  std::set<int> digest_columns = {};  // long text columns, printed as a 64-bit FNV-1a digest
  bool omit_null_last = false;        // leave out the last column where it is NULL
  bool only_with_rows = false;        // printed only when the run has rows in it
};

// The closed-loop protocol's rows, where a run has them (schema version 5).
std::vector<Section> ClosedLoopSections() {
  return {
      {"closed_loop_episodes",
       "SELECT episode, purpose, shift, level, onset_step, seed, policy, success, steps, "
       "final_coverage, max_coverage, scale_x, scale_y FROM closed_loop_episodes WHERE run_id = "
       "?1 ORDER BY episode",
       {},
       {},
       false,
       true},
      {"closed_loop_proposals",
       "SELECT window_id, episode, step, executed, deviation, realised FROM "
       "closed_loop_proposals WHERE run_id = ?1 ORDER BY window_id",
       {0},
       {3},
       false,
       true},
  };
}

// Every table a run writes, with the columns two identical runs must agree on.
const std::vector<Section>& Sections() {
  static const std::vector<Section> k = [] {
    std::vector<Section> all = {
        {"runs",
         "SELECT status, protocol, seed, data_source, data_sha256, error FROM runs "
         "WHERE run_id = ?1",
         {}},
        {"run_params",
         "SELECT name, value, text FROM run_params WHERE run_id = ?1 ORDER BY name",
         {},
         {},
         true},
        {"episodes",
         "SELECT episode, split, frames FROM episodes WHERE run_id = ?1 "
         "ORDER BY episode",
         {}},
        {"windows",
         "SELECT window_id, role, episode, start, family, rho, base_window_id, states, "
         "commands FROM windows WHERE run_id = ?1 ORDER BY window_id",
         {0, 6},
         {7, 8}},
        {"scores",
         "SELECT s.window_id, s.channel, s.value FROM scores s JOIN windows w "
         "USING (window_id) WHERE w.run_id = ?1 ORDER BY s.window_id, s.channel",
         {0}},
        {"metrics",
         "SELECT channel, subset, metric, value FROM metrics WHERE run_id = ?1 "
         "ORDER BY channel, subset, metric",
         {}},
        {"fits",
         "SELECT predictor, member, minimizer, iterations, initial_cost, final_cost, "
         "termination, num_residuals, num_parameters FROM fits WHERE run_id = ?1 "
         "ORDER BY predictor, member",
         {}},
        {"rollouts",
         "SELECT predictor, window_id, rmse FROM rollouts WHERE run_id = ?1 "
         "ORDER BY predictor, window_id",
         {1}},
        {"intervals",
         "SELECT channel, subset, metric, method, level, estimate, lower, upper, "
         "replicates, seed FROM intervals WHERE run_id = ?1 "
         "ORDER BY channel, subset, metric, method, level",
         {}},
        {"paired_tests",
         "SELECT channel_a, channel_b, subset, method, auc_a, auc_b, difference, "
         "variance, z, p_value FROM paired_tests WHERE run_id = ?1 "
         "ORDER BY channel_a, channel_b, subset, method",
         {}},
    };
    for (Section& s : ClosedLoopSections()) all.push_back(std::move(s));
    return all;
  }();
  return k;
}

std::string Digest(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ULL;
  char buf[24];
  std::snprintf(buf, sizeof buf, "#%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string Shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// True when `table` has `column` (a file of an older schema may lack it).
bool HasColumn(Database& db, const char* table, const char* column) {
  Statement st =
      db.Prepare(std::string("SELECT 1 FROM pragma_table_info('") + table + "') WHERE name = ?");
  st.Bind(1, column);
  return st.Step();
}

// True when `table` exists and holds rows of the run.
bool HasRows(Database& db, const char* table, std::int64_t run_id) {
  Statement exists = db.Prepare("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?");
  exists.Bind(1, table);
  if (!exists.Step()) return false;
  Statement st = db.Prepare(std::string("SELECT 1 FROM ") + table + " WHERE run_id = ? LIMIT 1");
  st.Bind(1, run_id);
  return st.Step();
}

}  // namespace

std::string DumpRun(ResultsReader& reader, std::int64_t run_id) {
  return DumpRun(internal::Connection(reader), run_id);
}

std::string DumpRun(Database& db, std::int64_t run_id) {
  std::map<std::int64_t, std::int64_t> ordinal;  // window_id -> position within the run
  {
    Statement st = db.Prepare("SELECT window_id FROM windows WHERE run_id = ? ORDER BY window_id");
    st.Bind(1, run_id);
    while (st.Step()) {
      const auto next = static_cast<std::int64_t>(ordinal.size());
      ordinal[st.ColumnInt(0)] = next;
    }
  }
  const bool param_text = HasColumn(db, "run_params", "text");
  const bool score_values = HasColumn(db, "score_values", "window_id");  // schema version 6
  std::ostringstream out;
  for (const Section& s : Sections()) {
    if (s.only_with_rows && !HasRows(db, s.table, run_id)) continue;
    out << "## " << s.table << "\n";
    std::string sql = s.sql;
    if (!param_text && std::string(s.table) == "run_params") {
      sql = "SELECT name, value, NULL FROM run_params WHERE run_id = ?1 ORDER BY name";
    }
    if (score_values && std::string(s.table) == "scores") {  // the run's range, not every run's
      sql =
          "SELECT v.window_id, c.channel, v.value FROM score_values v JOIN score_channels c "
          "USING (run_id, channel_no) WHERE v.run_id = ?1 ORDER BY v.window_id, c.channel";
    }
    Statement st = db.Prepare(sql);
    st.Bind(1, run_id);
    while (st.Step()) {
      sqlite3_stmt* raw = st.handle();
      int n = sqlite3_column_count(raw);
      if (s.omit_null_last && sqlite3_column_type(raw, n - 1) == SQLITE_NULL) --n;
      for (int c = 0; c < n; ++c) {
        if (c) out << '|';
        switch (sqlite3_column_type(raw, c)) {
          case SQLITE_NULL:
            out << "NULL";
            break;
          case SQLITE_INTEGER: {
            const std::int64_t v = sqlite3_column_int64(raw, c);
            if (s.window_columns.count(c)) {
              const auto it = ordinal.find(v);
              out << 'w' << (it == ordinal.end() ? -1 : it->second);
            } else {
              out << v;
            }
            break;
          }
          case SQLITE_FLOAT:
            out << Shortest(sqlite3_column_double(raw, c));
            break;
          default:
            out << (s.digest_columns.count(c) ? Digest(st.ColumnText(c)) : st.ColumnText(c));
        }
      }
      out << '\n';
    }
  }
  return out.str();
}

std::vector<std::pair<std::string, std::string>> SplitDump(const std::string& dump) {
  std::vector<std::pair<std::string, std::string>> out;
  std::istringstream in(dump);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) {
      out.emplace_back(line.substr(3), "");
    } else if (!out.empty()) {
      out.back().second += line + "\n";
    }
  }
  return out;
}

}  // namespace pcid::db
