// Fuzz target for the model-set JSON reader (eval/monitor/models.h).
//
// Input: the text of a model file, parsed with ParseModelSet. models.h promises "a file that
// loads can be scored": a model set that parses is put in a Monitor and scores one proposal of
// zeros, which must not throw.
//
// Normal outcomes: a ModelSet, or std::runtime_error from ParseModelSet (the documented type; its
// subclasses included). Anything else (std::invalid_argument or another exception escaping,
// Monitor or Score throwing on a loaded model set, a crash, a sanitizer report) is a finding.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "eval/monitor/models.h"
#include "eval/monitor/monitor.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  pcid::eval::ModelSet models;
  try {
    models = pcid::eval::ParseModelSet(text, "fuzz.model.json");
  } catch (const std::runtime_error&) {
    return 0;
  }
  const pcid::eval::ProposalShape shape = models.shape;
  pcid::eval::Monitor monitor(std::move(models));
  pcid::eval::Proposal proposal(shape);
  proposal.states.setZero();
  proposal.commands.setZero();
  const pcid::eval::MonitorResult result = monitor.Score(proposal);
  volatile bool sink = result.trigger;
  (void)sink;
  return 0;
}
