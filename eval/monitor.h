// Online use: score one decoded proposal with a loaded model set, without a database.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "eval/channels.h"
#include "eval/models.h"

namespace pcid::eval {

// A proposal in the data's own units (pixels for PushT): K + 1 positions and K goals.
struct Proposal {
  States states;
  Commands commands;
};

struct MonitorResult {
  bool trigger = false;
  WindowScores scores;  // every channel, including d_max and trigger
};

class Monitor {
 public:
  explicit Monitor(ModelSet models);
  // Standardizes with the model set's train statistics and scores every channel. Allocation-free.
  MonitorResult Score(const Proposal& proposal);
  const ModelSet& models() const { return models_; }

 private:
  ModelSet models_;
  ChannelScorer scorer_;
  Window window_;
};

// Parses one proposal line: 130 comma-separated numbers, the 33 positions (x, y) then the 32
// goals (x, y). Returns an error message instead on a wrong count, an unparsable field or a
// non-finite value.
std::optional<std::string> ParseProposalLine(std::string_view line, Proposal& out);

}  // namespace pcid::eval
