#include "eval/runner/import_scores.h"

#include <Eigen/Core>
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>
#include <string_view>

#include "db/npz.h"
#include "db/proposals.h"
#include "db/queries.h"
#include "db/results_store.h"
#include "eval/config/config.h"
#include "eval/data/sha256.h"
#include "eval/monitor/channel_catalogue.h"
#include "eval/protocol/closed_loop_metrics.h"
#include "eval/protocol/interval_writer.h"
#include "eval/protocol/metrics_writer.h"
#include "eval/protocol/run.h"
#include "stats/metrics.h"
#include "stats/random.h"

namespace pcid::eval {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

[[noreturn]] void Refuse(const std::string& path, std::size_t line, const std::string& problem) {
  throw ImportError(path + (line ? ":" + std::to_string(line) : std::string()) + ": " + problem);
}

std::string ReadWhole(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) Refuse(path, 0, "cannot be read");
  std::string bytes(static_cast<std::size_t>(std::max<std::streamoff>(in.tellg(), 0)), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()))) {
    Refuse(path, 0, "cannot be read");
  }
  return bytes;
}

// A CSV field without surrounding spaces (and a line's '\r').
std::string_view Trim(std::string_view f) {
  while (!f.empty() && (f.back() == ' ' || f.back() == '\r')) f.remove_suffix(1);
  while (!f.empty() && f.front() == ' ') f.remove_prefix(1);
  return f;
}

// The fields of one CSV line (no quoting: ids and numbers only).
std::vector<std::string_view> Fields(std::string_view line) {
  std::vector<std::string_view> out;
  for (std::size_t begin = 0;;) {
    const std::size_t comma = line.find(',', begin);
    out.push_back(Trim(line.substr(begin, comma - begin)));
    if (comma == std::string_view::npos) return out;
    begin = comma + 1;
  }
}

// One "window_id,score" line, parsed with std::from_chars (no locale, no allocation).
ScoreLine ParseLine(std::string_view text, std::size_t line, const std::string& path) {
  const std::size_t comma = text.find(',');
  const std::size_t fields =
      1 + static_cast<std::size_t>(std::count(text.begin(), text.end(), ','));
  if (fields != 2) {
    Refuse(path, line, std::to_string(fields) + " fields where 2 (window_id,score) were expected");
  }
  const std::string_view id = Trim(text.substr(0, comma));
  std::string_view value = Trim(text.substr(comma + 1));
  ScoreLine s;
  s.line = line;
  const auto [id_end, id_error] = std::from_chars(id.data(), id.data() + id.size(), s.window_id);
  if (id.empty() || id_error != std::errc() || id_end != id.data() + id.size()) {
    Refuse(path, line, "window_id '" + std::string(id) + "' is not an integer");
  }
  const std::string_view shown = value;  // as the file has it, for an error
  if (!value.empty() && value.front() == '+') value.remove_prefix(1);
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), s.score);
  const bool out_of_range = error == std::errc::result_out_of_range;
  if (value.empty() || (error != std::errc() && !out_of_range) ||
      end != value.data() + value.size()) {
    Refuse(path, line, "score '" + std::string(shown) + "' is not a number");
  }
  if (out_of_range || !std::isfinite(s.score)) {
    Refuse(path, line, "score '" + std::string(shown) + "' is not finite");
  }
  return s;
}

std::string FormatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

const db::NpyArray& NpzMember(const std::map<std::string, db::NpyArray>& arrays,
                              const std::string& path, const std::string& name) {
  const auto it = arrays.find(name);
  if (it == arrays.end()) {
    std::string have;
    for (const auto& [k, v] : arrays) have += (have.empty() ? "" : ", ") + k;
    Refuse(path, 0,
           "no array '" + name + "' (it has: " + (have.empty() ? "none" : have) +
               "); expected window_id and score");
  }
  if (it->second.shape.size() != 1) {
    Refuse(path, 0,
           "array '" + name + "' has " + std::to_string(it->second.shape.size()) +
               " dimensions; expected a 1-d array");
  }
  return it->second;
}

// The zip signature tells an .npz from CSV text.
bool IsZip(const std::string& text) { return text.rfind("PK\x03\x04", 0) == 0; }

std::vector<ScoreLine> ParseScoreText(const std::string& text, const std::string& path) {
  return IsZip(text) ? ParseScoreNpz(text, path) : ParseScoreCsv(text, path);
}

// The connection set up for a bulk insert while it lives (outside a transaction, as SQLite
// requires): foreign-key checks off -- an import's window ids were all matched to the run's
// scored windows, and checking each insert's reference again costs a third of the insert -- and
// a page cache of 256 MiB, which holds the new channel's range of score_values and the windows
// its evaluation reads back before the commit.
class BulkInsertScope {
 public:
  explicit BulkInsertScope(db::Database& d) : d_(d) {
    d_.Exec("PRAGMA foreign_keys=OFF; PRAGMA cache_size=-262144");
  }
  ~BulkInsertScope() {
    try {
      d_.Exec("PRAGMA foreign_keys=ON; PRAGMA cache_size=-2000");
    } catch (const std::exception&) {
      // The connection is closed by its owner right after a failed import.
    }
  }
  BulkInsertScope(const BulkInsertScope&) = delete;
  BulkInsertScope& operator=(const BulkInsertScope&) = delete;

 private:
  db::Database& d_;
};

// The run an import goes into: the latest complete one for 0; it must be complete.
db::RunRow ResolveCompleteRun(db::Database& db, std::int64_t run_id) {
  if (run_id == 0) {
    const std::vector<std::int64_t> complete = db::CompleteRuns(db);
    if (complete.empty()) throw ImportError(db.path() + ": no complete run to import into");
    run_id = complete.back();
  }
  const std::optional<db::RunRow> run = db::ReadRun(db, run_id);
  if (!run) throw ImportError(db.path() + ": no run " + std::to_string(run_id));
  if (run->status != db::status::kComplete) {
    throw ImportError(db.path() + ": run " + std::to_string(run_id) + " is " + run->status +
                      ", not complete");
  }
  return *run;
}

// The name must be new to the run and to pcid's catalogue, and fit the paired-difference names
// ("a-b") and subset names.
void CheckName(db::ResultsStore& store, std::int64_t run_id, const std::string& name) {
  CheckChannelName(name);
  for (const db::ChannelRow& c : db::RunChannels(store.db(), run_id)) {
    if (c.channel == name) {
      throw ImportError("channel name '" + name + "' clashes with a channel run " +
                        std::to_string(run_id) + " already has");
    }
  }
  // The run's numbered score channels, even one the catalogue does not list.
  db::Statement st =
      store.db().Prepare("SELECT 1 FROM score_channels WHERE channel = ? AND run_id = ?");
  st.Bind(1, name).Bind(2, run_id);
  if (st.Step()) {
    throw ImportError("channel name '" + name + "' clashes with scores run " +
                      std::to_string(run_id) + " already has");
  }
}

db::ChannelRow CatalogueRow(db::ResultsStore& store, const ChannelScores& o, std::int64_t run_id) {
  std::int64_t position = 0;
  for (const db::ChannelRow& c : db::RunChannels(store.db(), run_id)) {
    position = std::max(position, c.position + 1);
  }
  db::ChannelRow row;
  row.channel = o.channel;
  row.position = position;
  row.kind = std::string(KindName(ChannelKind::kScore));
  row.label = o.channel;
  const bool function = o.sha256.empty();
  row.definition = !o.description.empty() ? o.description
                   : function             ? "scores of " + o.source
                                          : "imported scores";
  row.table1_row = function ? "function" : "imported";
  row.supports = "what its provider states of it; here, how it ranks these windows";
  row.does_not_establish =
      function ? "anything about how the function computes its score: pcid called it on each "
                 "proposal and evaluates what it returned"
               : "how it was computed, or anything pcid did not measure: pcid stores and "
                 "evaluates the scores, it did not compute them";
  row.direction = DirectionToString(o.direction);
  row.source_file = o.source;
  row.source_sha256 = o.sha256;
  row.imported_at = db::UtcNow();
  return row;
}

// tau of the new channel from its calibration-window scores, with the run's k and B.
double WriteTau(db::ResultsStore& store, std::int64_t run_id, const std::string& channel,
                const Config& config) {
  std::vector<double> cal;
  for (const db::ScoreRow& r :
       store.Scores(run_id, channel, {std::string(db::role::kCalibration)})) {
    cal.push_back(r.value);
  }
  if (cal.empty()) return std::nan("");
  const auto b = static_cast<std::int64_t>(cal.size());
  const std::int64_t k = static_cast<std::int64_t>(
      store.Param(run_id, std::string(db::param::kTauK))
          .value_or(static_cast<double>(ThresholdIndex(b, config.trigger.level))));
  const double tau = stats::OrderStatistic(cal, static_cast<std::size_t>(std::min(k, b)));
  store.SetParam(run_id, db::param::Tau(channel), tau);
  store.SetParam(run_id, db::param::TauK(channel), static_cast<double>(k));
  store.SetParam(run_id, db::param::TauB(channel), static_cast<double>(b));
  return tau;
}

// Metrics and intervals of the new channel alone, with the run's replicates, level and seed, and
// every score channel of the run minus the new one as paired differences.
void WriteEvaluation(db::ResultsStore& store, std::int64_t run_id, const std::string& channel,
                     const Config& config) {
  WriteMetrics(store, run_id, {channel});
  IntervalWriterOptions iw;
  iw.replicates = config.intervals.replicates;
  iw.level = config.intervals.level;
  iw.seed = stats::DeriveSeed(config.seed, {stats::Tag("bootstrap")});
  iw.num_threads = config.num_threads;
  iw.only = {channel};
  for (const db::ChannelRow& c : db::RunChannels(store.db(), run_id)) {
    if (c.kind == KindName(ChannelKind::kScore) && c.channel != channel) {
      iw.pairs.emplace_back(c.channel, channel);
    }
  }
  WriteIntervals(store, run_id, iw);
  if (HasClosedLoop(store.db(), run_id)) {  // its closed-loop proposal and episode metrics
    ClosedLoopMetricOptions m = ClosedLoopMetricOptionsFor(config);
    m.only = {channel};
    WriteClosedLoopMetrics(store, run_id, m);
  }
}

// One function channel's scores of every proposal, `batch_size` windows per call, checked: n
// finite numbers for a batch of n.
std::vector<double> CallFunction(const FunctionChannel& f, const db::Proposals& p,
                                 const std::vector<std::int64_t>& ids, std::size_t batch_size) {
  const std::size_t n = p.rows.size(), K = p.horizon, dz = p.state_dim, da = p.command_dim;
  std::vector<double> out;
  out.reserve(n);
  for (std::size_t begin = 0; begin < n; begin += batch_size) {
    ProposalBatch b;
    b.n = std::min(batch_size, n - begin);
    b.horizon = K;
    b.state_dim = dz;
    b.command_dim = da;
    b.states = p.states.data() + begin * (K + 1) * dz;
    b.commands = p.commands.data() + begin * K * da;
    b.window_ids = ids.data() + begin;
    const std::vector<double> s = f.score(b);
    if (s.size() != b.n) {
      throw ImportError("channel " + f.name + ": " + std::to_string(s.size()) +
                        " scores returned for a batch of " + std::to_string(b.n) + " windows");
    }
    for (std::size_t k = 0; k < b.n; ++k) {
      if (!std::isfinite(s[k])) {
        throw ImportError("channel " + f.name + ": the score of window " +
                          std::to_string(ids[begin + k]) + " is " + FormatNumber(s[k]) +
                          ", not finite");
      }
    }
    out.insert(out.end(), s.begin(), s.end());
  }
  return out;
}

}  // namespace

void ScoreFunctionChannels(db::ResultsStore& store, std::int64_t run_id, const Config& config,
                           const std::vector<FunctionChannel>& channels, std::size_t batch_size,
                           std::ostream& log) {
  if (channels.empty()) return;
  if (batch_size == 0) throw std::invalid_argument("channel batch size: must be at least 1");
  for (const FunctionChannel& f : channels) CheckName(store, run_id, f.name);
  const db::Proposals proposals = db::ReadProposals(store.db(), run_id);
  std::vector<std::int64_t> ids(proposals.rows.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = proposals.rows[i].window_id;
  for (const FunctionChannel& f : channels) {
    const Clock::time_point start = Clock::now();
    const ChannelScores c{f.name,
                          f.direction,
                          f.description,
                          f.source,
                          "",
                          ids,
                          CallFunction(f, proposals, ids, batch_size)};
    const BulkInsertScope unchecked(store.db());
    db::Transaction tx(store.db());
    AddChannel(store, run_id, config, c);
    tx.Commit();
    log << "  channel " << f.name << ": " << ids.size() << " proposals scored and evaluated ("
        << Seconds(start) << " s)\n";
  }
}

const char* DirectionToString(Direction d) { return d == Direction::kLower ? "lower" : "higher"; }

bool StringToDirection(const std::string& text, Direction* d) {
  if (text == "higher" || text == "lower") {
    *d = text == "lower" ? Direction::kLower : Direction::kHigher;
    return true;
  }
  return false;
}

std::vector<ScoreLine> ReadScoreCsv(const std::string& path) {
  return ParseScoreCsv(ReadWhole(path), path);
}

std::vector<ScoreLine> ReadScoreFile(const std::string& path) {
  return ParseScoreText(ReadWhole(path), path);
}

std::vector<ScoreLine> ReadScoreNpz(const std::string& path) {
  return ParseScoreNpz(ReadWhole(path), path);
}

std::vector<ScoreLine> ParseScoreNpz(const std::string& bytes, const std::string& path) {
  std::map<std::string, db::NpyArray> arrays;
  try {
    arrays = db::ParseNpz(bytes, path);
  } catch (const std::runtime_error& e) {
    throw ImportError(e.what());
  }
  const db::NpyArray& ids = NpzMember(arrays, path, "window_id");
  const db::NpyArray& values = NpzMember(arrays, path, "score");
  if (ids.size() != values.size()) {
    Refuse(path, 0,
           "window_id has " + std::to_string(ids.size()) + " items and score " +
               std::to_string(values.size()) + "; one score per window id");
  }
  std::vector<std::int64_t> id;
  std::vector<double> score;
  try {
    id = db::NpyToInt64(ids, path + ": window_id");
    score = db::NpyToDouble(values, path + ": score");
  } catch (const std::runtime_error& e) {
    throw ImportError(e.what());
  }
  std::vector<ScoreLine> out(id.size());
  for (std::size_t i = 0; i < id.size(); ++i) {
    if (!std::isfinite(score[i])) {
      Refuse(path, 0,
             "score[" + std::to_string(i) + "] (window " + std::to_string(id[i]) + ") is " +
                 FormatNumber(score[i]) + ", not finite");
    }
    out[i] = {id[i], score[i], i + 1};
  }
  if (out.empty()) Refuse(path, 0, "window_id and score are empty");
  return out;
}

std::vector<ScoreLine> ParseScoreCsv(const std::string& text, const std::string& path) {
  if (text.empty()) Refuse(path, 0, "empty file (expected the header window_id,score)");
  const std::string_view all(text);
  std::size_t begin = std::min(all.find('\n'), all.size());
  const std::string_view header = all.substr(0, begin);
  if (Fields(header) != std::vector<std::string_view>{"window_id", "score"}) {
    Refuse(path, 1, "header '" + std::string(Trim(header)) + "' is not window_id,score");
  }
  std::vector<ScoreLine> out;
  out.reserve(static_cast<std::size_t>(std::count(all.begin(), all.end(), '\n')));
  for (std::size_t n = 2; begin < all.size(); ++n) {
    const std::size_t end = std::min(all.find('\n', begin + 1), all.size());
    const std::string_view line = all.substr(begin + 1, end - begin - 1);
    begin = end;
    if (line.empty() || line == "\r") continue;
    out.push_back(ParseLine(line, n, path));
  }
  if (out.empty()) Refuse(path, 0, "no scores after the header");
  return out;
}

std::vector<double> MatchWindows(const std::vector<ScoreLine>& lines,
                                 const std::vector<std::int64_t>& scored, const std::string& path) {
  std::vector<double> out(scored.size());
  std::vector<std::size_t> seen(scored.size(), 0);  // the line that scored each window
  std::size_t next = 0;  // where the window after the last one is: files in id order need no search
  for (const ScoreLine& l : lines) {
    const auto it = next < scored.size() && scored[next] == l.window_id
                        ? scored.begin() + static_cast<std::ptrdiff_t>(next)
                        : std::lower_bound(scored.begin(), scored.end(), l.window_id);
    if (it == scored.end() || *it != l.window_id) {
      Refuse(path, l.line,
             "window " + std::to_string(l.window_id) + " is not a scored window of this run");
    }
    const auto i = static_cast<std::size_t>(it - scored.begin());
    if (seen[i]) {
      Refuse(path, l.line,
             "window " + std::to_string(l.window_id) + " is scored twice (first on line " +
                 std::to_string(seen[i]) + ")");
    }
    seen[i] = l.line;
    out[i] = l.score;
    next = i + 1;
  }
  std::size_t missing = 0;
  std::string first;
  for (std::size_t i = 0; i < scored.size(); ++i) {
    if (seen[i]) continue;
    if (missing++ < 5) first += (first.empty() ? "" : ", ") + std::to_string(scored[i]);
  }
  if (missing) {
    Refuse(path, 0,
           std::to_string(missing) + " of the run's " + std::to_string(scored.size()) +
               " scored windows have no score (" + first + (missing > 5 ? ", ..." : "") +
               "); pcid export lists them");
  }
  return out;
}

ImportResult ImportScores(const ImportOptions& o, std::ostream& log) {
  if (!std::filesystem::exists(o.db)) throw std::runtime_error(o.db + ": no such database");
  db::ResultsStore store(o.db);
  const db::RunRow run = ResolveCompleteRun(store.db(), o.run_id);
  CheckName(store, run.run_id, o.channel);
  ImportResult result;
  result.run_id = run.run_id;
  const Clock::time_point read_start = Clock::now();
  const std::string text = ReadWhole(o.file);
  Sha256 hash;
  hash.Update(text);
  result.sha256 = hash.HexDigest();
  const std::vector<std::int64_t> scored = db::ScoredWindowIds(store.db(), run.run_id);
  std::vector<double> scores = MatchWindows(ParseScoreText(text, o.file), scored, o.file);
  const Config config = ParseConfig(run.config, "run " + std::to_string(run.run_id) + "'s config");
  result.seconds_read = Seconds(read_start);
  result.windows = scores.size();
  log << "pcid import-scores: " << scores.size() << " scores for run " << run.run_id
      << " checked in " << result.seconds_read << " s; evaluating channel " << o.channel << "\n";
  const BulkInsertScope unchecked(store.db());
  db::Transaction tx(store.db());
  ChannelScores add;
  add.channel = o.channel;
  add.direction = o.direction;
  add.description = o.description;
  add.source = std::filesystem::absolute(o.file).string();
  add.sha256 = result.sha256;
  add.window_ids = scored;
  add.scores = std::move(scores);
  const AddedChannel added = AddChannel(store, run.run_id, config, add);
  const Clock::time_point commit = Clock::now();
  tx.Commit();
  result.tau = added.tau;
  result.seconds_store = added.seconds_store + Seconds(commit);
  result.seconds_metrics = added.seconds_metrics;
  return result;
}

void CheckChannelName(const std::string& name) {
  const bool well_formed = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.';
  });
  if (!well_formed) {
    throw ImportError("channel name '" + name + "': use letters, digits, '_' and '.' only");
  }
  if (ChannelByName(name)) {
    throw ImportError("channel name '" + name + "' clashes with pcid's channel of that name");
  }
}

AddedChannel AddChannel(db::ResultsStore& store, std::int64_t run_id, const Config& config,
                        const ChannelScores& c) {
  const Clock::time_point start = Clock::now();
  if (c.window_ids.size() != c.scores.size()) {
    throw ImportError("channel " + c.channel + ": " + std::to_string(c.scores.size()) +
                      " scores for " + std::to_string(c.window_ids.size()) + " windows");
  }
  const double sign = c.direction == Direction::kLower ? -1.0 : 1.0;
  const std::int64_t no = store.ScoreChannel(run_id, c.channel);
  const Eigen::VectorXd stored =
      sign * Eigen::Map<const Eigen::VectorXd>(c.scores.data(),
                                               static_cast<Eigen::Index>(c.scores.size()));
  store.InsertScores(run_id, no, c.window_ids, {stored.data(), c.scores.size()});
  store.InsertChannel(run_id, CatalogueRow(store, c, run_id));
  AddedChannel out;
  out.seconds_store = Seconds(start);
  const Clock::time_point evaluate = Clock::now();
  out.tau = WriteTau(store, run_id, c.channel, config);
  WriteEvaluation(store, run_id, c.channel, config);
  out.seconds_metrics = Seconds(evaluate);
  return out;
}

}  // namespace pcid::eval
