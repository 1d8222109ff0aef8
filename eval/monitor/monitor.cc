#include "eval/monitor/monitor.h"

#include <charconv>
#include <cmath>
#include <stdexcept>

#include "eval/monitor/simulation.h"

namespace pcid::eval {

Monitor::Monitor(std::shared_ptr<const ModelSet> models)
    : models_(std::move(models)), scorer_(models_), window_(models_->shape) {
  std::string error;
  if (!models_->IsValid(&error)) throw std::invalid_argument("Monitor: " + error);
}

Monitor::Monitor(ModelSet models) : Monitor(std::make_shared<const ModelSet>(std::move(models))) {}

Monitor Monitor::Load(const std::string& path, bool d_consist) {
  ModelSet models = LoadModelSet(path);
  if (!d_consist && models.consistency.enabled) {
    if (models.trigger_score == Info(ChannelId::kDConsist).name) {
      throw std::invalid_argument(path + ": the trigger reads d_consist, which cannot be left out");
    }
    models.consistency = ConsistencyModel{};
  }
  return Monitor(std::make_shared<const ModelSet>(std::move(models)));
}

std::optional<std::string> CheckProposal(const ProposalShape& shape, const ConstMatrixView& states,
                                         const ConstMatrixView& commands) {
  if (states.rows() != shape.states() || states.cols() != shape.state_dim) {
    return "states have shape (" + std::to_string(states.rows()) + ", " +
           std::to_string(states.cols()) + "), the model set needs (K + 1, d_z) = (" +
           std::to_string(shape.states()) + ", " + std::to_string(shape.state_dim) + ")";
  }
  if (commands.rows() != shape.horizon || commands.cols() != shape.command_dim) {
    return "commands have shape (" + std::to_string(commands.rows()) + ", " +
           std::to_string(commands.cols()) + "), the model set needs (K, d_a) = (" +
           std::to_string(shape.horizon) + ", " + std::to_string(shape.command_dim) + ")";
  }
  if (!states.allFinite()) return "states hold a non-finite value (NaN or Inf)";
  if (!commands.allFinite()) return "commands hold a non-finite value (NaN or Inf)";
  return std::nullopt;
}

MonitorResult Monitor::Score(const ConstMatrixView& states, const ConstMatrixView& commands) {
  if (auto error = CheckProposal(models_->shape, states, commands)) {
    throw std::invalid_argument(*error);
  }
  const Standardizer& s = models_->standardizer;
  s.StandardizeStates(states, window_.z);
  s.StandardizeCommands(commands, window_.a);
  if (!window_.z.allFinite() || !window_.a.allFinite()) {
    throw std::invalid_argument(
        "the proposal holds a value too large to standardize (it overflows to Inf)");
  }
  MonitorResult r;
  r.scores = scorer_.Score(window_);
  r.trigger = r.scores[ChannelId::kTrigger] > 0.5;
  return r;
}

MonitorResult Monitor::Score(const Proposal& p) { return Score(p.states, p.commands); }

MonitorResult Monitor::Score(const ConstMatrixView& states, const ConstMatrixView& commands,
                             const Eigen::Vector2d& pusher_velocity) {
  if (!models_->physics.enabled) {  // before the table, whose pose needs PushT's layout
    throw std::invalid_argument(
        "this model set has no d_sim (physics off: " + models_->physics.off_reason + ")");
  }
  if (!pusher_velocity.allFinite()) throw std::invalid_argument("pusher_velocity must be finite");
  if (auto error = CheckProposal(models_->shape, states, commands)) {
    throw std::invalid_argument(*error);
  }
  physics::PushTEnv table = TableAt(states.row(0), pusher_velocity);
  return Score(states, commands, table);
}

MonitorResult Monitor::Score(const ConstMatrixView& states, const ConstMatrixView& commands,
                             physics::PushTEnv& table) {
  if (!models_->physics.enabled) {
    throw std::invalid_argument(
        "this model set has no d_sim (physics off: " + models_->physics.off_reason + ")");
  }
  MonitorResult r = Score(states, commands);
  r.scores.sim_deviation = SimulateAndCompare(table, states, commands);
  SetSimulationReference(models_->physics.tolerance, r.scores);
  return r;
}

std::optional<std::string> ParseProposalLine(std::string_view line, const ProposalShape& shape,
                                             Proposal& out) {
  const int expected = shape.proposal_numbers();
  const int state_numbers = shape.states() * shape.state_dim;
  if (out.states.rows() != shape.states() || out.states.cols() != shape.state_dim ||
      out.commands.rows() != shape.horizon || out.commands.cols() != shape.command_dim) {
    out = Proposal(shape);
  }
  int count = 0;
  std::size_t pos = 0;
  while (pos <= line.size()) {
    std::size_t comma = line.find(',', pos);
    if (comma == std::string_view::npos) comma = line.size();
    std::string_view f = line.substr(pos, comma - pos);
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t' || f.back() == '\r')) {
      f.remove_suffix(1);
    }
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    if (f.empty() || ec != std::errc() || ptr != f.data() + f.size()) {
      return "field " + std::to_string(count + 1) + " ('" + std::string(f.substr(0, 32)) +
             "') is not a number";
    }
    if (!std::isfinite(v)) return "field " + std::to_string(count + 1) + " is not finite";
    if (count < state_numbers) {
      out.states(count / shape.state_dim, count % shape.state_dim) = v;
    } else if (count < expected) {
      const int k = count - state_numbers;
      out.commands(k / shape.command_dim, k % shape.command_dim) = v;
    }
    ++count;
    pos = comma + 1;
  }
  if (count != expected) {
    return "expected " + std::to_string(expected) + " numbers (" + std::to_string(shape.states()) +
           " states of " + std::to_string(shape.state_dim) + " then " +
           std::to_string(shape.horizon) + " commands of " + std::to_string(shape.command_dim) +
           "), got " + std::to_string(count);
  }
  return std::nullopt;
}

}  // namespace pcid::eval
