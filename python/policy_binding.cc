#include "python/policy_binding.h"

#include <pybind11/numpy.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <string>

#include "eval/closed_loop/flow_policy.h"
#include "python/arrays.h"

namespace py = pybind11;
namespace pe = pcid::eval;

namespace pcid::python {
namespace {

pe::FlowChunkPolicy Load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw py::value_error(path + ": cannot open the flow policy file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    return pe::FlowChunkPolicy(pe::ParseFlowPolicyJson(text, path));
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
}

// The decision for the Python arguments (ValueError for bad ones).
pe::FlowDecision Decide(const pe::FlowChunkPolicy& policy, py::handle observation,
                        py::handle last_goal, int samples) {
  if (samples < 1) throw py::value_error("samples must be >= 1");
  const Eigen::VectorXd o = FiniteVector(observation, 5, "observation");
  const Eigen::Vector2d g = last_goal.is_none()
                                ? Eigen::Vector2d(o.head<2>())
                                : Eigen::Vector2d(FiniteVector(last_goal, 2, "last_goal"));
  return policy.Sample(o, g, samples);
}

// The matrices as one (N, rows, cols) array.
py::array_t<double> Stack(const std::vector<Eigen::MatrixXd>& m) {
  const auto n = static_cast<py::ssize_t>(m.size());
  const py::ssize_t rows = m.front().rows(), cols = m.front().cols();
  py::array_t<double> out({n, rows, cols});
  auto a = out.mutable_unchecked<3>();
  for (py::ssize_t j = 0; j < n; ++j) {
    for (py::ssize_t r = 0; r < rows; ++r) {
      for (py::ssize_t c = 0; c < cols; ++c) a(j, r, c) = m[static_cast<std::size_t>(j)](r, c);
    }
  }
  return out;
}

// (N, K, 2) goals, sample 0 the one the closed loop executes.
py::array_t<double> Sample(const pe::FlowChunkPolicy& policy, py::handle observation,
                           py::handle last_goal, int samples) {
  return Stack(Decide(policy, observation, last_goal, samples).commands);
}

// (N, K + 1, 5) states of a joint-mode policy.
py::array_t<double> SampleStates(const pe::FlowChunkPolicy& policy, py::handle observation,
                                 py::handle last_goal, int samples) {
  if (!policy.model().joint) {
    throw py::value_error(
        "sample_states: this policy samples goals only (flow_policy.mode = "
        "\"action\"); its states are the world model's");
  }
  return Stack(Decide(policy, observation, last_goal, samples).states);
}

}  // namespace

void BindPolicy(py::module_& m) {
  py::class_<pe::FlowChunkPolicy>(
      m, "FlowPolicy",
      "FlowPolicy(path): the flow-matching chunk policy a run fitted (closed_loop.policy = "
      "\"flow_matching\"), from its model file <db>.run<ID>.flow_policy.json. ValueError for a "
      "file that does not hold a valid model.")
      .def(py::init(&Load), py::arg("path"))
      .def("sample", &Sample, py::arg("observation"), py::arg("last_goal") = py::none(),
           py::arg("samples") = 1,
           "sample(observation, last_goal=None, samples=1) -> (samples, K, 2) array\n\n"
           "The decision's chunks of K position goals (pixels) for observation (5,) = pusher x, "
           "y, block x, y, angle, after the last goal issued (2,) (None: the pusher's position, "
           "as before the first decision). Sample 0 is the chunk the closed loop executes. The "
           "same arguments give the same chunks: the noise is seeded by the policy's seed and "
           "the inputs' bits. ValueError for inputs of the wrong size or not finite.")
      .def("sample_states", &SampleStates, py::arg("observation"),
           py::arg("last_goal") = py::none(), py::arg("samples") = 1,
           "sample_states(observation, last_goal=None, samples=1) -> (samples, K + 1, 5) array\n\n"
           "A joint-mode policy's (flow_policy.mode = \"joint\") own prediction of the states "
           "of the same samples as sample(): row 0 the observation, then the state after each "
           "goal (pusher x, y, block x, y, angle). ValueError for an action-mode policy.")
      .def_property_readonly(
          "joint", [](const pe::FlowChunkPolicy& p) { return p.model().joint; },
          "True when each sample is goals and states (flow_policy.mode = \"joint\")")
      .def_property_readonly(
          "chunk", [](const pe::FlowChunkPolicy& p) { return p.model().chunk; },
          "K, goals per chunk")
      .def_property_readonly(
          "samples", [](const pe::FlowChunkPolicy& p) { return p.model().samples; },
          "samples the run drew per decision")
      .def_property_readonly(
          "steps", [](const pe::FlowChunkPolicy& p) { return p.model().steps; },
          "Euler steps per sample")
      .def_property_readonly(
          "coefficients", [](const pe::FlowChunkPolicy& p) { return p.model().coefficients; },
          "DCT coefficients per axis of a chunk (0: the goals themselves)");
}

}  // namespace pcid::python
