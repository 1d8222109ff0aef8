// Online use: score decoded proposals with a loaded model set, without a database, TOML or the
// CLI. A Monitor shares its model set (immutable, reference-counted) and owns its scratch, so
// copying a monitor is safe and cheap; use one monitor per thread.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "eval/monitor/channels.h"
#include "eval/monitor/models.h"
#include "eval/physics/pusht.h"

namespace pcid::eval {

// A proposal in the data's own units (pixels for PushT): K + 1 states (rows of d_z numbers) and
// K commands (rows of d_a numbers).
struct Proposal {
  Eigen::MatrixXd states;
  Eigen::MatrixXd commands;
  Proposal() = default;
  explicit Proposal(const ProposalShape& s)
      : states(s.states(), s.state_dim), commands(s.horizon, s.command_dim) {}
};

struct MonitorResult {
  bool trigger = false;
  WindowScores scores;  // every channel, including d_max and trigger
};

// Any-stride views, so that row-major buffers (NumPy arrays) are read without a copy.
using ConstMatrixView =
    Eigen::Ref<const Eigen::MatrixXd, 0, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>>;

class Monitor {
 public:
  explicit Monitor(std::shared_ptr<const ModelSet> models);
  explicit Monitor(ModelSet models);
  // LoadModelSet(path), shared. Without `d_consist`, the model set's variable-horizon predictor
  // is dropped and d_consist is not scored (NaN): its 69 network calls are more than half of a
  // proposal's cost. Throws std::invalid_argument when the trigger reads d_consist.
  static Monitor Load(const std::string& path, bool d_consist = true);

  // Standardizes with the model set's train statistics and scores every channel. Allocation-free.
  // Throws std::invalid_argument when the shapes differ from the model set's, a value is not
  // finite or standardizing overflows it (the message says which, in the words `pcid score`
  // uses).
  MonitorResult Score(const Proposal& proposal);
  MonitorResult Score(const ConstMatrixView& states, const ConstMatrixView& commands);
  // Score with d_sim as well (model sets whose physics is on, PushT's layouts): the proposal's
  // commands run on a fresh PushT table placed at its first state, the pusher moving at
  // `pusher_velocity` (px/s, the physical state a proposal does not carry; PushTEnv's
  // PusherVelocity() in a policy loop). Exact for the pusher; with the block, approximate,
  // because a fresh table holds no contact history (eval/monitor/simulation.h gives the
  // measured error). Throws std::invalid_argument when the physics is off.
  MonitorResult Score(const ConstMatrixView& states, const ConstMatrixView& commands,
                      const Eigen::Vector2d& pusher_velocity);
  // The same on a table the caller holds at the proposal's first frame, e.g. one carried along
  // the episode, which holds the contact state too: exact. The table is advanced K steps.
  MonitorResult Score(const ConstMatrixView& states, const ConstMatrixView& commands,
                      physics::PushTEnv& table);

  const ModelSet& models() const { return *models_; }
  const std::shared_ptr<const ModelSet>& shared_models() const { return models_; }
  const ProposalShape& shape() const { return models_->shape; }

 private:
  std::shared_ptr<const ModelSet> models_;
  ChannelScorer scorer_;
  Window window_;
};

// What is wrong with a proposal of this shape for a model set of shape `shape`, or nullopt when
// it is usable: wrong rows or columns, or a non-finite value.
std::optional<std::string> CheckProposal(const ProposalShape& shape, const ConstMatrixView& states,
                                         const ConstMatrixView& commands);

// Parses one proposal line: shape.proposal_numbers() comma-separated numbers, the K + 1 states
// (d_z numbers each) then the K commands (d_a each). Returns an error message instead on a wrong
// count, an unparsable field or a non-finite value.
std::optional<std::string> ParseProposalLine(std::string_view line, const ProposalShape& shape,
                                             Proposal& out);

}  // namespace pcid::eval
