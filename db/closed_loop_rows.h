// The closed-loop protocol's rows (schema version 5; docs/closed_loop.md): one closed_loop_episodes
// row per episode the policy ran on the physics, one closed_loop_proposals row per proposal (a
// `windows` row of role 'closed_loop' whose `start` is its control step), and the proposals'
// scores in score_values like any window's. The quantities are defined where they are computed
// (eval/closed_loop/episode.h); this layer stores and reads them as generic rows.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "db/results_store.h"

namespace pcid::db {

struct ClosedLoopEpisodeRow {
  std::int64_t episode = 0;
  std::string purpose;  // vocabulary.h purpose::
  std::string shift;    // the shift's name, e.g. "none", "block_scale"
  double level = 1.0;
  std::optional<std::int64_t> onset_step;  // the fault's t_f; none for a shift without an onset
  std::int64_t seed = 0;
  std::string policy;
  bool success = false;
  std::int64_t steps = 0;
  double final_coverage = 0.0;
  std::optional<double> max_coverage;      // the episode's highest coverage (schema 7)
  std::optional<double> scale_x, scale_y;  // the T's scales, where the shift sets them (schema 7)
};

struct ClosedLoopProposalRow {
  std::int64_t window_id = 0;
  std::int64_t episode = 0;
  std::int64_t step = 0;
  std::string executed_json;  // the executed prefix's states, JSON rows in data units (may be
                              // left empty by a reader that does not ask for them)
  double deviation = 0.0;     // px
  bool realised = true;
};

// The writer of one run's closed-loop rows, its statements prepared once. Rows go into the
// caller's Transaction; a proposal's window must be inserted first (ResultsStore::InsertWindow).
class ClosedLoopWriter {
 public:
  ClosedLoopWriter(ResultsStore& store, std::int64_t run_id);
  ~ClosedLoopWriter();
  ClosedLoopWriter(const ClosedLoopWriter&) = delete;
  ClosedLoopWriter& operator=(const ClosedLoopWriter&) = delete;

  void InsertEpisode(const ClosedLoopEpisodeRow& row);
  void InsertProposal(const ClosedLoopProposalRow& row);

 private:
  struct Prepared;
  std::int64_t run_id_;
  std::unique_ptr<Prepared> prepared_;
};

// Whether the run has closed-loop episodes.
bool HasClosedLoop(ResultsReader& reader, std::int64_t run_id);
// The run's closed-loop episodes, by episode.
std::vector<ClosedLoopEpisodeRow> ClosedLoopEpisodes(ResultsReader& reader, std::int64_t run_id);
// The run's closed-loop proposals in window order, without their executed states.
std::vector<ClosedLoopProposalRow> ClosedLoopProposals(ResultsReader& reader, std::int64_t run_id);
// One episode's proposals in step order, with their executed states.
std::vector<ClosedLoopProposalRow> ClosedLoopEpisodeProposals(ResultsReader& reader,
                                                              std::int64_t run_id,
                                                              std::int64_t episode);
// A channel's score of every closed-loop proposal of the run, in window order (empty when the
// channel has none).
std::vector<double> ClosedLoopScores(ResultsReader& reader, std::int64_t run_id,
                                     const std::string& channel);

// A test shift level of the run: its shift, level, and whether its episodes have an onset.
struct ClosedLoopLevel {
  std::string shift;
  double level = 1.0;
  bool onset = false;
};
// The run's test shift levels in the order of their first episode.
std::vector<ClosedLoopLevel> ClosedLoopTestLevels(ResultsReader& reader, std::int64_t run_id);

// One window's score of one channel, or nullopt.
std::optional<double> WindowScore(ResultsReader& reader, std::int64_t run_id,
                                  std::int64_t window_id, const std::string& channel);

}  // namespace pcid::db
