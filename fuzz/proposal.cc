// Fuzz target for the proposal-line parser of `pcid score` (eval/monitor/monitor.h).
//
// Input: one proposal line (comma-separated numbers). It is parsed with ParseProposalLine for the
// PushT shape (ProposalShape{}: d_z = d_a = 2, K = 32) and for a small 3-D shape (d_z = d_a = 3,
// K = 14, H = 2), each time into a Proposal sized for the other shape, so that the parser's
// resizing is exercised too. A line that parses must pass CheckProposal and is scored by a Monitor
// of a hand-built model set of that shape (linear networks with zero weights), which must not
// throw.
//
// Normal outcomes: nullopt or an error message from ParseProposalLine (it does not throw).
// Anything else (an exception, a parsed proposal CheckProposal rejects, a crash, a sanitizer
// report) is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>
#include <string_view>

#include "eval/monitor/models.h"
#include "eval/monitor/monitor.h"

namespace {

using pcid::eval::ModelSet;
using pcid::eval::NetModel;
using pcid::eval::ProposalShape;

NetModel LinearNet(int inputs, int outputs) {
  NetModel n{pcid::predictors::Mlp(pcid::predictors::MlpArchitecture{inputs, {}, outputs}), {}};
  n.theta.assign(static_cast<std::size_t>(n.mlp.num_parameters()), 0.0);
  return n;
}

// The smallest valid calibrated model set of `shape`: identity standardization, zero networks.
ModelSet TinyModels(const ProposalShape& shape) {
  ModelSet m;
  m.shape = shape;
  m.standardizer.z_mean = Eigen::RowVectorXd::Zero(shape.state_dim);
  m.standardizer.z_std = Eigen::RowVectorXd::Ones(shape.state_dim);
  m.standardizer.a_mean = Eigen::RowVectorXd::Zero(shape.command_dim);
  m.standardizer.a_std = Eigen::RowVectorXd::Ones(shape.command_dim);
  for (int k = 0; k < 2; ++k) {
    m.ensemble.push_back(LinearNet(shape.one_step_inputs(), shape.state_dim));
  }
  m.history = LinearNet(shape.history_inputs(), shape.state_dim);
  m.direct = LinearNet(shape.direct_inputs(), shape.direct_outputs());
  m.c_sr = 1.0;
  m.tau = 0.0;
  return m;
}

void Check(std::string_view line, pcid::eval::Monitor& monitor, pcid::eval::Proposal& out) {
  const ProposalShape& shape = monitor.shape();
  const std::optional<std::string> error = pcid::eval::ParseProposalLine(line, shape, out);
  if (error) return;
  if (pcid::eval::CheckProposal(shape, out.states, out.commands)) std::abort();
  const pcid::eval::MonitorResult r = monitor.Score(out);
  volatile bool sink = r.trigger;
  (void)sink;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static pcid::eval::Monitor pusht(TinyModels(ProposalShape{}));
  static pcid::eval::Monitor small(TinyModels(ProposalShape{3, 3, 14, 2}));
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  pcid::eval::Proposal a(small.shape()), b(pusht.shape());
  Check(line, pusht, a);
  Check(line, small, b);
  return 0;
}
