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
