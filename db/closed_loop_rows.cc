#include "db/closed_loop_rows.h"

#include "db/database.h"
#include "db/vocabulary.h"

namespace pcid::db {

struct ClosedLoopWriter::Prepared {
  explicit Prepared(Database& db)
      : episode(db.Prepare(
            "INSERT INTO closed_loop_episodes(run_id, episode, purpose, shift, level, onset_step, "
            "seed, policy, success, steps, final_coverage, max_coverage, scale_x, scale_y) "
            "VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?)")),
        proposal(db.Prepare(
            "INSERT INTO closed_loop_proposals(window_id, run_id, episode, step, executed, "
            "deviation, realised) VALUES (?,?,?,?,?,?,?)")) {}
  Statement episode, proposal;
};

ClosedLoopWriter::ClosedLoopWriter(ResultsStore& store, std::int64_t run_id)
    : run_id_(run_id), prepared_(std::make_unique<Prepared>(internal::Connection(store))) {}

ClosedLoopWriter::~ClosedLoopWriter() = default;

void ClosedLoopWriter::InsertEpisode(const ClosedLoopEpisodeRow& e) {
  Statement& st = prepared_->episode;
  st.Bind(1, run_id_).Bind(2, e.episode).Bind(3, e.purpose).Bind(4, e.shift).Bind(5, e.level);
  st.Bind(6, e.onset_step).Bind(7, e.seed).Bind(8, e.policy);
  st.Bind(9, static_cast<std::int64_t>(e.success)).Bind(10, e.steps).Bind(11, e.final_coverage);
  st.Bind(12, e.max_coverage).Bind(13, e.scale_x).Bind(14, e.scale_y);
  st.Run();
}

void ClosedLoopWriter::InsertProposal(const ClosedLoopProposalRow& p) {
  Statement& st = prepared_->proposal;
  st.Bind(1, p.window_id).Bind(2, run_id_).Bind(3, p.episode).Bind(4, p.step);
  st.Bind(5, p.executed_json).Bind(6, p.deviation).Bind(7, static_cast<std::int64_t>(p.realised));
  st.Run();
}

bool HasClosedLoop(ResultsReader& reader, std::int64_t run_id) {
  Statement st = internal::Connection(reader).Prepare(
      "SELECT 1 FROM closed_loop_episodes WHERE run_id = ? LIMIT 1");
  st.Bind(1, run_id);
  return st.Step();
}

std::vector<ClosedLoopEpisodeRow> ClosedLoopEpisodes(ResultsReader& reader, std::int64_t run_id) {
  Statement st = internal::Connection(reader).Prepare(
      "SELECT episode, purpose, shift, level, onset_step, seed, policy, success, steps, "
      "final_coverage, max_coverage, scale_x, scale_y FROM closed_loop_episodes WHERE run_id = ? "
      "ORDER BY episode");
  st.Bind(1, run_id);
  std::vector<ClosedLoopEpisodeRow> out;
  while (st.Step()) {
    ClosedLoopEpisodeRow e;
    e.episode = st.ColumnInt(0);
    e.purpose = st.ColumnText(1);
    e.shift = st.ColumnText(2);
    e.level = st.ColumnDouble(3);
    if (!st.ColumnIsNull(4)) e.onset_step = st.ColumnInt(4);
    e.seed = st.ColumnInt(5);
    e.policy = st.ColumnText(6);
    e.success = st.ColumnInt(7) != 0;
    e.steps = st.ColumnInt(8);
    e.final_coverage = st.ColumnDouble(9);
    if (!st.ColumnIsNull(10)) e.max_coverage = st.ColumnDouble(10);
    if (!st.ColumnIsNull(11)) e.scale_x = st.ColumnDouble(11);
    if (!st.ColumnIsNull(12)) e.scale_y = st.ColumnDouble(12);
    out.push_back(std::move(e));
  }
  return out;
}

namespace {

std::vector<ClosedLoopProposalRow> ReadProposalRows(Statement& st, bool executed) {
  std::vector<ClosedLoopProposalRow> out;
  while (st.Step()) {
    ClosedLoopProposalRow p;
    p.window_id = st.ColumnInt(0);
    p.episode = st.ColumnInt(1);
    p.step = st.ColumnInt(2);
    p.deviation = st.ColumnDouble(3);
    p.realised = st.ColumnInt(4) != 0;
    if (executed) p.executed_json = st.ColumnText(5);
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace

std::vector<ClosedLoopProposalRow> ClosedLoopProposals(ResultsReader& reader, std::int64_t run_id) {
  Statement st = internal::Connection(reader).Prepare(
      "SELECT window_id, episode, step, deviation, realised FROM closed_loop_proposals WHERE "
      "run_id = ? ORDER BY window_id");
  st.Bind(1, run_id);
  return ReadProposalRows(st, false);
}

std::vector<ClosedLoopProposalRow> ClosedLoopEpisodeProposals(ResultsReader& reader,
                                                              std::int64_t run_id,
                                                              std::int64_t episode) {
  Statement st = internal::Connection(reader).Prepare(
      "SELECT window_id, episode, step, deviation, realised, executed FROM closed_loop_proposals "
      "WHERE run_id = ? AND episode = ? ORDER BY step");
  st.Bind(1, run_id).Bind(2, episode);
  return ReadProposalRows(st, true);
}

std::vector<double> ClosedLoopScores(ResultsReader& reader, std::int64_t run_id,
                                     const std::string& channel) {
  Statement st = internal::Connection(reader).Prepare(
      "SELECT value FROM closed_loop_scores WHERE run_id = ? AND channel = ? ORDER BY window_id");
  st.Bind(1, run_id).Bind(2, channel);
  std::vector<double> out;
  while (st.Step()) out.push_back(st.ColumnDouble(0));
  return out;
}

std::vector<ClosedLoopLevel> ClosedLoopTestLevels(ResultsReader& reader, std::int64_t run_id) {
  Statement st = internal::Connection(reader).Prepare(
      "SELECT shift, level, MAX(onset_step IS NOT NULL) FROM closed_loop_episodes WHERE run_id = "
      "? AND purpose = ? GROUP BY shift, level ORDER BY MIN(episode)");
  st.Bind(1, run_id).Bind(2, purpose::kTest);
  std::vector<ClosedLoopLevel> out;
  while (st.Step()) out.push_back({st.ColumnText(0), st.ColumnDouble(1), st.ColumnInt(2) != 0});
  return out;
}

std::optional<double> WindowScore(ResultsReader& reader, std::int64_t run_id,
                                  std::int64_t window_id, const std::string& channel) {
  Statement st = internal::Connection(reader).Prepare(
      "SELECT v.value FROM score_channels c CROSS JOIN score_values v ON v.run_id = c.run_id AND "
      "v.channel_no = c.channel_no AND v.window_id = ?2 WHERE c.run_id = ?1 AND c.channel = ?3");
  st.Bind(1, run_id).Bind(2, window_id).Bind(3, channel);
  if (!st.Step()) return std::nullopt;
  return st.ColumnDouble(0);
}

}  // namespace pcid::db
