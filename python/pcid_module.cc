// _pcid: the pybind11 extension behind the Python package `pcid` (python/pcid/__init__.py).
//
//   errors.h           C++ exceptions as Python ones, the words of array messages
//   arrays.h           NumPy arrays read in place by Eigen, or converted
//   monitor_binding.h  Monitor: load, score, score_batch
//   run_binding.h      run, config_text, default_config
//   physics_binding.h  PushTTable, behind pcid.PushTEnv
//   results_binding.h  read_proposals, behind pcid.Results.proposals
//   this file          simulate, catalogue, DIAGNOSTIC_VECTOR, and the module itself
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "eval/data/simulator.h"
#include "eval/monitor/channel_catalogue.h"
#include "pcid_version.h"
#include "python/arrays.h"
#include "python/errors.h"
#include "python/monitor_binding.h"
#include "python/physics_binding.h"
#include "python/policy_binding.h"
#include "python/results_binding.h"
#include "python/run_binding.h"

namespace pcid::python {
namespace {

py::list Simulate(std::int64_t episodes, std::int64_t seed, std::int64_t min_frames,
                  std::int64_t max_frames, int dims) {
  pe::SimulatorOptions o;
  o.episodes = episodes;
  o.min_frames = min_frames;
  o.max_frames = max_frames;
  o.dims = dims;
  std::string error;
  if (!o.IsValid(&error)) ThrowValue(error);
  if (seed < 0) ThrowValue("seed must be >= 0, not " + std::to_string(seed));
  std::vector<pe::Episode> eps;
  {
    py::gil_scoped_release release;
    eps = pe::SimulateEpisodes(o, static_cast<std::uint64_t>(seed));
  }
  py::list out;
  for (const pe::Episode& e : eps) out.append(py::make_tuple(ToArray(e.z), ToArray(e.a)));
  return out;
}

// The diagnostic vector g in the order of docs/channels.md (paper section 3.3), as the catalogue
// flags it.
std::vector<std::string> DiagnosticVector() {
  std::vector<std::string> g = {"rz1", "rz2", "rz3", "ra1", "ra2", "d_rms", "r_spread", "u"};
  std::vector<std::string> flagged;
  for (const pe::ChannelInfo& c : pe::ChannelCatalogue()) {
    if (c.diagnostic_vector) flagged.emplace_back(c.name);
  }
  bool same = flagged.size() == g.size();
  for (const std::string& name : g) {
    same = same && std::find(flagged.begin(), flagged.end(), name) != flagged.end();
  }
  return same ? g : flagged;  // the catalogue wins if it ever changes
}

py::tuple Catalogue() {
  const auto& cat = pe::ChannelCatalogue();
  py::tuple out(cat.size());
  for (std::size_t i = 0; i < cat.size(); ++i) {
    const pe::ChannelInfo& c = cat[i];
    py::dict d;
    d["name"] = std::string(c.name);
    d["position"] = i;
    d["kind"] = std::string(pe::KindName(c.kind));
    d["label"] = std::string(c.label);
    d["definition"] = std::string(c.definition);
    d["equation"] = std::string(c.equation);
    d["table1_row"] = std::string(c.table1_row);
    d["closed_loop_only"] = pe::IsClosedLoopChannel(c.id);
    d["supports"] = std::string(c.supports);
    d["does_not_establish"] = std::string(c.does_not_establish);
    d["diagnostic_vector"] = c.diagnostic_vector;
    d["binary"] = c.binary;
    d["paper_auc"] = c.paper_auc;
    d["paper_ap"] = c.paper_ap;
    out[i] = d;
  }
  return out;
}

// The module's functions beyond the monitor's and the runs': simulate, catalogue, _view_info.
void BindFunctions(py::module_& m) {
  m.def("simulate", &Simulate, py::arg("episodes") = 10, py::arg("seed") = 0,
        py::arg("min_frames") = 60, py::arg("max_frames") = 190, py::arg("dims") = 2,
        R"doc(simulate(episodes=10, seed=0, min_frames=60, max_frames=190, dims=2) -> list

Episodes of the embedded PushT pusher simulator (a PD-controlled point following smooth random
goal paths in the 512 x 512 workspace; see docs/running.md, "Data"), as ``pcid run`` simulates them
(its default data is ``simulate(206, seed=0)``; the ``[simulator]`` keys).

Returns a list of (states, commands) pairs of float64 arrays, each of shape (frames, dims): the
position before each command and the position goal issued at that frame. The window starting at
frame s is states[s : s + K + 1], commands[s : s + K].)doc");
  m.def("catalogue", &Catalogue,
        "catalogue() -> tuple\n\nThe channel catalogue: a tuple of dicts (name, position, kind, "
        "label, definition, "
        "equation, table1_row, closed_loop_only, supports, does_not_establish, "
        "diagnostic_vector, binary, paper_auc, paper_ap), in catalogue order; closed_loop_only "
        "marks the closed loop's own channels (a_var, d_last, ...), which need an episode.");
  m.def("_view_info", &ViewInfo, py::arg("array"),
        "_view_info(array) -> (bool, numpy.ndarray)\n\nFor tests: (read_in_place, matrix_as_read) "
        "for a 2-D array as score() reads it.");
}

}  // namespace
}  // namespace pcid::python

PYBIND11_MODULE(_pcid, m) {
  namespace py = pybind11;
  m.doc() =
      "pcid's C++ core: Monitor (online scoring of proposals), run (the evaluation protocol), "
      "config_text, simulate, catalogue. Use the package `pcid`, which re-exports these.";
  // Every docstring starts with its own signature line (pybind11's would show py::handle types).
  py::options options;
  options.disable_function_signatures();
  m.attr("code_version") = kPcidCodeVersion;
  m.attr("ProposalShape") = pcid::python::ShapeType();
  {
    py::tuple g(0);
    const std::vector<std::string> names = pcid::python::DiagnosticVector();
    g = py::tuple(names.size());
    for (std::size_t i = 0; i < names.size(); ++i) g[i] = names[i];
    m.attr("DIAGNOSTIC_VECTOR") = g;
  }

  pcid::python::BindMonitor(m);
  pcid::python::BindRun(m);
  pcid::python::BindFunctions(m);
  pcid::python::BindPhysics(m);
  pcid::python::BindPolicy(m);
  pcid::python::BindResults(m);
}
