#include "db/proposals.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "db/npz.h"
#include "db/queries.h"
#include "db/schema.h"
#include "db/vocabulary.h"

namespace pcid::db {
namespace {

// The run's per-coordinate statistics of one kind (z or a), d of them.
struct Affine {
  std::vector<double> mean, scale;  // x = x~ * scale + mean
};
Affine ReadAffine(Database& db, std::int64_t run_id, std::string_view mean_prefix,
                  std::string_view std_prefix, std::size_t d) {
  const double eps = Param(db, run_id, std::string(param::kEpsilon)).value_or(0.0);
  Affine a;
  for (std::size_t j = 0; j < d; ++j) {
    const std::string i = std::to_string(j);
    const auto mean = Param(db, run_id, std::string(mean_prefix) + i);
    const auto sd = Param(db, run_id, std::string(std_prefix) + i);
    if (!mean || !sd) {
      throw std::runtime_error("run " + std::to_string(run_id) + " stores no " +
                               std::string(mean_prefix) + i + " / " + std::string(std_prefix) + i +
                               ": its proposals cannot be put back in data units");
    }
    a.mean.push_back(*mean);
    a.scale.push_back(*sd + eps);
  }
  return a;
}

// Appends the rows of `m` (rows x d, standardized) in data units to `out`.
void AppendRestored(const std::vector<std::vector<double>>& m, std::size_t rows, const Affine& a,
                    std::int64_t window_id, std::vector<double>& out) {
  if (m.size() != rows) {
    throw std::runtime_error("window " + std::to_string(window_id) + ": " +
                             std::to_string(m.size()) + " rows where " + std::to_string(rows) +
                             " were expected");
  }
  for (const std::vector<double>& r : m) {
    if (r.size() != a.mean.size()) {
      throw std::runtime_error("window " + std::to_string(window_id) + ": a row of " +
                               std::to_string(r.size()) + " numbers where " +
                               std::to_string(a.mean.size()) + " were expected");
    }
    for (std::size_t j = 0; j < r.size(); ++j) out.push_back(r[j] * a.scale[j] + a.mean[j]);
  }
}

std::string Number(double v) {
  if (std::isnan(v)) return "";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

std::vector<std::vector<double>> ParseMatrixJson(const std::string& json, const std::string& what) {
  std::vector<std::vector<double>> out;
  const char* p = json.c_str();
  const auto fail = [&] { throw std::runtime_error(what + ": not a JSON matrix of numbers"); };
  const auto skip = [&] {
    while (*p == ' ' || *p == '\n' || *p == '\t' || *p == '\r') ++p;
  };
  skip();
  if (*p++ != '[') fail();
  skip();
  while (*p == '[') {
    ++p;
    out.emplace_back();
    skip();
    while (*p != ']') {
      char* end = nullptr;
      out.back().push_back(std::strtod(p, &end));
      if (end == p) fail();
      p = end;
      skip();
      if (*p == ',') ++p, skip();
    }
    ++p;
    skip();
    if (*p == ',') ++p, skip();
  }
  if (*p++ != ']') fail();
  skip();
  if (*p) fail();
  return out;
}

namespace {

// The score rows of the run's first score channel (parameter 1: the run): every channel of a run
// scores the same windows (the protocol writes all of a window's channels together, and an
// import or a function channel must score exactly these windows).
constexpr const char* kScoredWindows =
    "score_values WHERE run_id = ?1 AND channel_no = (SELECT MIN(channel_no) FROM score_channels "
    "WHERE run_id = ?1)";

// A file of an older schema, opened read-only, has no score_values to read.
void RequireCurrentSchema(Database& db) {
  const int version = StoredSchemaVersion(db);
  if (version != 0 && version < kSchemaVersion) {
    throw std::runtime_error("database '" + db.path() + "' has schema version " +
                             std::to_string(version) + "; open it once with this pcid (e.g. pcid " +
                             "runs --db FILE) to upgrade it to version " +
                             std::to_string(kSchemaVersion));
  }
}

}  // namespace

std::vector<std::int64_t> ScoredWindowIds(Database& db, std::int64_t run_id) {
  RequireCurrentSchema(db);
  Statement st =
      db.Prepare(std::string("SELECT window_id FROM ") + kScoredWindows + " ORDER BY window_id");
  st.Bind(1, run_id);
  std::vector<std::int64_t> out;
  while (st.Step()) out.push_back(st.ColumnInt(0));
  return out;
}

Proposals ReadProposals(Database& db, std::int64_t run_id) {
  RequireCurrentSchema(db);
  if (!ReadRun(db, run_id)) throw std::runtime_error("no run " + std::to_string(run_id));
  Proposals p;
  p.run_id = run_id;
  Statement st = db.Prepare(
      "SELECT w.window_id, w.role, w.episode, w.start, w.family, w.rho, w.base_window_id, "
      "w.source, w.states, w.commands, p.realised, e.success FROM windows w "
      "LEFT JOIN closed_loop_proposals p USING (window_id) "
      "LEFT JOIN closed_loop_episodes e ON e.run_id = p.run_id AND e.episode = p.episode "
      "WHERE w.window_id IN (SELECT window_id FROM " +
      std::string(kScoredWindows) + ") ORDER BY w.window_id");
  st.Bind(1, run_id);
  Affine z, a;
  while (st.Step()) {
    ProposalRow r;
    r.window_id = st.ColumnInt(0);
    r.role = st.ColumnText(1);
    r.episode = st.ColumnInt(2);
    r.start = st.ColumnInt(3);
    if (!st.ColumnIsNull(4)) r.family = st.ColumnText(4);
    r.rho = st.ColumnIsNull(5) ? std::nan("") : st.ColumnDouble(5);
    if (!st.ColumnIsNull(6)) r.base_window_id = st.ColumnInt(6);
    if (!st.ColumnIsNull(7)) r.source = st.ColumnText(7);
    r.label = r.role == role::kPerturbed ? 1 : r.role == role::kNominal ? 0 : -1;
    if (!st.ColumnIsNull(10)) r.realised = static_cast<std::int8_t>(st.ColumnInt(10));
    if (!st.ColumnIsNull(11)) r.success = static_cast<std::int8_t>(st.ColumnInt(11));
    const std::string what = "window " + std::to_string(r.window_id);
    const auto states = ParseMatrixJson(st.ColumnText(8), what + " states");
    const auto commands = ParseMatrixJson(st.ColumnText(9), what + " commands");
    if (p.rows.empty()) {
      if (states.empty() || commands.empty()) throw std::runtime_error(what + ": empty proposal");
      p.horizon = commands.size();
      p.state_dim = states.front().size();
      p.command_dim = commands.front().size();
      z = ReadAffine(db, run_id, param::kStateMeanPrefix, param::kStateStdPrefix, p.state_dim);
      a = ReadAffine(db, run_id, param::kCommandMeanPrefix, param::kCommandStdPrefix,
                     p.command_dim);
    }
    AppendRestored(states, p.horizon + 1, z, r.window_id, p.states);
    AppendRestored(commands, p.horizon, a, r.window_id, p.commands);
    p.rows.push_back(std::move(r));
  }
  if (p.rows.empty()) {
    throw std::runtime_error("run " + std::to_string(run_id) + " has no scored windows");
  }
  return p;
}

void WriteProposalsCsv(const Proposals& p, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << "window_id,role,family,rho,episode,start,base_window_id,label,source,realised,success";
  for (std::size_t t = 0; t <= p.horizon; ++t) {
    for (std::size_t j = 0; j < p.state_dim; ++j) out << ",z_" << t << "_" << j;
  }
  for (std::size_t t = 0; t < p.horizon; ++t) {
    for (std::size_t k = 0; k < p.command_dim; ++k) out << ",a_" << t << "_" << k;
  }
  out << "\n";
  const std::size_t zn = (p.horizon + 1) * p.state_dim, an = p.horizon * p.command_dim;
  for (std::size_t n = 0; n < p.rows.size(); ++n) {
    const ProposalRow& r = p.rows[n];
    out << r.window_id << "," << r.role << "," << r.family << "," << Number(r.rho) << ","
        << r.episode << "," << r.start << ","
        << (r.base_window_id ? std::to_string(r.base_window_id) : "") << ","
        << (r.label >= 0 ? std::to_string(r.label) : "") << "," << r.source << ","
        << (r.realised >= 0 ? std::to_string(r.realised) : "") << ","
        << (r.success >= 0 ? std::to_string(r.success) : "");
    for (std::size_t i = 0; i < zn; ++i) out << "," << Number(p.states[n * zn + i]);
    for (std::size_t i = 0; i < an; ++i) out << "," << Number(p.commands[n * an + i]);
    out << "\n";
  }
  if (!out.flush()) throw std::runtime_error(path + ": write failed");
}

void WriteProposalsNpz(const Proposals& p, const std::string& path) {
  const std::size_t n = p.rows.size();
  std::vector<std::int64_t> id, episode, start, base;
  std::vector<std::string> role, family, source;
  std::vector<double> rho;
  std::vector<std::int8_t> label, realised, success;
  for (const ProposalRow& r : p.rows) {
    id.push_back(r.window_id);
    episode.push_back(r.episode);
    start.push_back(r.start);
    base.push_back(r.base_window_id);
    role.push_back(r.role);
    family.push_back(r.family);
    source.push_back(r.source);
    rho.push_back(r.rho);
    label.push_back(r.label);
    realised.push_back(r.realised);
    success.push_back(r.success);
  }
  NpzWriter w(path);
  w.Add("window_id", {n}, id);
  w.Add("role", role);
  w.Add("family", family);
  w.Add("rho", {n}, rho);
  w.Add("episode", {n}, episode);
  w.Add("start", {n}, start);
  w.Add("base_window_id", {n}, base);
  w.Add("label", {n}, label);
  w.Add("source", source);
  w.Add("realised", {n}, realised);
  w.Add("success", {n}, success);
  w.Add("states", {n, p.horizon + 1, p.state_dim}, p.states);
  w.Add("commands", {n, p.horizon, p.command_dim}, p.commands);
  w.Close();
}

}  // namespace pcid::db
