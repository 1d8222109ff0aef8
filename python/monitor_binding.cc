#include "python/monitor_binding.h"

#include <pybind11/numpy.h>

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "eval/monitor/channel_catalogue.h"
#include "eval/monitor/channels.h"
#include "eval/monitor/monitor.h"
#include "python/arrays.h"
#include "python/errors.h"
#include "stats/parallel.h"

namespace pcid::python {

py::object& ShapeType() {
  static py::object* const type = new py::object(
      py::module_::import("collections")
          .attr("namedtuple")("ProposalShape",
                              py::make_tuple("state_dim", "command_dim", "horizon", "history"),
                              py::arg("module") = "pcid"));
  return *type;
}

namespace {

py::str Interned(std::string_view text) {
  PyObject* s = PyUnicode_FromStringAndSize(text.data(), static_cast<Py_ssize_t>(text.size()));
  if (!s) throw py::error_already_set();
  PyUnicode_InternInPlace(&s);
  return py::reinterpret_steal<py::str>(s);
}

class PyMonitor {
 public:
  explicit PyMonitor(pe::Monitor monitor) : monitor_(std::move(monitor)) {
    channels_ = pe::ActiveChannels(monitor_.models());
    keys_.push_back(Interned("trigger"));
    for (pe::ChannelId id : channels_) {
      if (id == pe::ChannelId::kTrigger) continue;
      if (pe::IsSimulationChannel(id)) {  // only with the physical state: score(pusher_velocity=)
        sim_values_.push_back(id);
        sim_keys_.push_back(Interned(pe::Info(id).name));
        continue;
      }
      values_.push_back(id);
      keys_.push_back(Interned(pe::Info(id).name));
    }
  }

  static PyMonitor Load(py::handle path_obj, bool d_consist) {
    const std::string path = PathText(path_obj);
    return Translate([&] {
      std::error_code ec;
      if (!std::filesystem::exists(path, ec)) {
        ThrowFileNotFound(path + ": cannot open model file (no such file)", path);
      }
      try {
        return PyMonitor(pe::Monitor::Load(path, d_consist));
      } catch (const std::runtime_error& e) {
        ThrowValue(e.what());  // names the file and the field
      } catch (const std::invalid_argument& e) {
        ThrowValue(e.what());
      }
    });
  }

  py::object Shape() const {
    const pe::ProposalShape& s = monitor_.shape();
    return ShapeType()(s.state_dim, s.command_dim, s.horizon, s.history);
  }

  py::tuple Channels() const {
    py::tuple t(channels_.size());
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      t[i] = py::str(std::string(pe::Info(channels_[i]).name));
    }
    return t;
  }

  py::tuple Keys() const {
    py::tuple t(keys_.size());
    for (std::size_t i = 0; i < keys_.size(); ++i) t[i] = keys_[i];
    return t;
  }

  const pe::ModelSet& models() const { return monitor_.models(); }
  const pe::Monitor& monitor() const { return monitor_; }

  py::dict Score(py::handle states_obj, py::handle commands_obj, py::handle velocity_obj) {
    const py::array states = AsFloat64(states_obj, "states", false);
    const py::array commands = AsFloat64(commands_obj, "commands", false);
    RequireOneProposal(states, "states", "(K + 1, d_z)", monitor_.shape().states(),
                       monitor_.shape().state_dim);
    RequireOneProposal(commands, "commands", "(K, d_a)", monitor_.shape().horizon,
                       monitor_.shape().command_dim);
    pe::MonitorResult r;
    try {
      if (velocity_obj.is_none()) {
        r = monitor_.Score(View2(states), View2(commands));
      } else {
        const py::array v = AsFloat64(velocity_obj, "pusher_velocity", false);
        if (v.ndim() != 1 || v.shape(0) != 2) ThrowValue("pusher_velocity must have shape (2,)");
        const Eigen::Vector2d velocity(*static_cast<const double*>(v.data(0)),
                                       *static_cast<const double*>(v.data(1)));
        r = monitor_.Score(View2(states), View2(commands), velocity);
      }
    } catch (const std::invalid_argument& e) {
      ThrowValue(e.what());
    }
    PyObject* d = PyDict_New();
    if (!d) throw py::error_already_set();
    py::dict out = py::reinterpret_steal<py::dict>(d);
    if (PyDict_SetItem(d, keys_[0].ptr(), r.trigger ? Py_True : Py_False) != 0) {
      throw py::error_already_set();
    }
    for (std::size_t i = 0; i < values_.size(); ++i) {
      PyObject* v = PyFloat_FromDouble(r.scores[values_[i]]);
      if (!v) throw py::error_already_set();
      const int rc = PyDict_SetItem(d, keys_[i + 1].ptr(), v);
      Py_DECREF(v);
      if (rc != 0) throw py::error_already_set();
    }
    if (!velocity_obj.is_none()) {
      for (std::size_t i = 0; i < sim_values_.size(); ++i)
        out[sim_keys_[i]] = r.scores[sim_values_[i]];
    }
    return out;
  }

  py::dict ScoreBatch(py::handle states_obj, py::handle commands_obj, long threads) {
    const py::array states = AsFloat64(states_obj, "states", true);
    const py::array commands = AsFloat64(commands_obj, "commands", true);
    const py::ssize_t n = CheckBatch(states, commands, threads);
    std::int64_t workers = threads > 0 ? threads : std::thread::hardware_concurrency();
    workers = std::clamp<std::int64_t>(workers, 1, std::max<std::int64_t>(n, 1));
    BatchOutputs out = AllocateBatch(n);
    if (n == 0) return out.dict;

    // One monitor per worker (copies share the model set, each owns its scratch), made here so
    // that no score() call on this monitor runs meanwhile (score() holds the GIL).
    std::vector<pe::Monitor> monitors(static_cast<std::size_t>(workers), monitor_);
    const char* s_base = static_cast<const char*>(states.data());
    const char* c_base = static_cast<const char*>(commands.data());
    const py::ssize_t s0 = states.strides(0), s1 = states.strides(1), s2 = states.strides(2);
    const py::ssize_t c0 = commands.strides(0), c1 = commands.strides(1), c2 = commands.strides(2);
    const py::ssize_t s_rows = states.shape(1), s_cols = states.shape(2);
    const py::ssize_t c_rows = commands.shape(1), c_cols = commands.shape(2);
    std::atomic<py::ssize_t> first_bad{n};
    BatchFailures bad(static_cast<std::size_t>(workers), n);
    auto work = [&](std::int64_t w) noexcept {
      const std::size_t t = static_cast<std::size_t>(w);
      const py::ssize_t begin = n * w / workers, end = n * (w + 1) / workers;
      pe::Monitor& m = monitors[t];
      for (py::ssize_t i = begin; i < end; ++i) {
        if (i > first_bad.load(std::memory_order_relaxed)) return;  // an earlier one failed
        try {
          const pe::MonitorResult r = m.Score(View(s_base + i * s0, s_rows, s_cols, s1, s2),
                                              View(c_base + i * c0, c_rows, c_cols, c1, c2));
          out.trigger[i] = r.trigger;
          for (std::size_t c = 0; c < values_.size(); ++c) out.values[c][i] = r.scores[values_[c]];
          continue;
        } catch (const std::exception& e) {
          bad.Record(t, i, e.what(), dynamic_cast<const std::invalid_argument*>(&e) != nullptr);
        } catch (...) {
          bad.Record(t, i, "unknown error", false);
        }
        py::ssize_t seen = first_bad.load();
        while (i < seen && !first_bad.compare_exchange_weak(seen, i)) {
        }
        return;
      }
    };
    {
      py::gil_scoped_release release;
      pcid::stats::ParallelFor(workers, static_cast<int>(workers), work);
    }
    bad.RaiseFirst(n);
    return out.dict;
  }

 private:
  // score_batch's outputs, allocated with the GIL held; the workers write through the pointers.
  struct BatchOutputs {
    py::dict dict;
    bool* trigger = nullptr;
    std::vector<double*> values;
  };

  // Each worker's first failed proposal (index n: none), its message and whether it was bad input
  // (ValueError) rather than a failure of the monitor (RuntimeError).
  struct BatchFailures {
    BatchFailures(std::size_t workers, py::ssize_t n)
        : index(workers, n), message(workers), is_input(workers, 0) {}
    void Record(std::size_t worker, py::ssize_t i, std::string what, bool input) {
      index[worker] = i;
      message[worker] = std::move(what);
      is_input[worker] = input;
    }
    // Raises the earliest failure of the batch, if any.
    void RaiseFirst(py::ssize_t n) const {
      const std::size_t worst =
          static_cast<std::size_t>(std::min_element(index.begin(), index.end()) - index.begin());
      if (index[worst] >= n) return;
      const std::string text = "proposal " + std::to_string(index[worst]) + ": " + message[worst];
      if (is_input[worst]) ThrowValue(text);
      PyErr_SetString(PyExc_RuntimeError, text.c_str());
      throw py::error_already_set();
    }
    std::vector<py::ssize_t> index;
    std::vector<std::string> message;
    std::vector<char> is_input;
  };

  // The batch's N, after checking both arrays' shapes against the model's and `threads`.
  py::ssize_t CheckBatch(const py::array& states, const py::array& commands, long threads) const {
    const pe::ProposalShape& shape = monitor_.shape();
    RequireBatch(states, "states", "(N, K + 1, d_z)", shape.states(), shape.state_dim);
    RequireBatch(commands, "commands", "(N, K, d_a)", shape.horizon, shape.command_dim);
    const py::ssize_t n = states.shape(0);
    if (commands.shape(0) != n) {
      ThrowValue("states hold " + std::to_string(n) + " proposals and commands " +
                 std::to_string(commands.shape(0)) + ": both need the same N along the first axis");
    }
    if (threads < 0) {
      ThrowValue("threads must be >= 0 (0 = every core), not " + std::to_string(threads));
    }
    return n;
  }

  BatchOutputs AllocateBatch(py::ssize_t n) const {
    BatchOutputs out;
    py::array_t<bool> trigger(n);
    out.trigger = trigger.mutable_data();
    out.dict[keys_[0]] = trigger;
    for (std::size_t c = 0; c < values_.size(); ++c) {
      py::array_t<double> v(n);
      out.values.push_back(v.mutable_data());
      out.dict[keys_[c + 1]] = v;
    }
    return out;
  }

  void RequireOneProposal(const py::array& a, const char* what, const char* symbolic, int rows,
                          int cols) const {
    if (a.ndim() == 2) return;  // CheckProposal judges the extents
    ThrowValue(std::string(what) + " have " + Dimensions(a) + ", shape " + ShapeText(a) +
               "; score takes one proposal, " + what + " of shape " + symbolic + " = (" +
               std::to_string(rows) + ", " + std::to_string(cols) +
               ") (score_batch takes N of them)");
  }

  // CheckProposal's words, with the leading N.
  void RequireBatch(const py::array& a, const char* what, const char* symbolic, int rows,
                    int cols) const {
    if (a.ndim() != 3) {
      ThrowValue(std::string(what) + " have " + Dimensions(a) + ", shape " + ShapeText(a) +
                 "; score_batch takes " + symbolic + " = (N, " + std::to_string(rows) + ", " +
                 std::to_string(cols) + ")");
    }
    if (a.shape(1) != rows || a.shape(2) != cols) {
      ThrowValue(std::string(what) + " have shape " + ShapeText(a) + ", the model set needs " +
                 symbolic + " = (" + std::to_string(a.shape(0)) + ", " + std::to_string(rows) +
                 ", " + std::to_string(cols) + ")");
    }
  }

  pe::Monitor monitor_;
  std::vector<pe::ChannelId> channels_;  // active, catalogue order (trigger included)
  std::vector<pe::ChannelId> values_;    // the float outputs: channels_ without the trigger
  std::vector<py::str> keys_;            // output keys: "trigger", then values_' names
  // d_sim and its parts: scored only with the physical state (score's pusher_velocity)
  std::vector<pe::ChannelId> sim_values_;
  std::vector<py::str> sim_keys_;
};

constexpr const char* kScoreDoc = R"doc(score(states, commands, pusher_velocity=None) -> dict

Scores one proposal with every channel of the model set.

Parameters
----------
states : array_like, shape (K + 1, d_z)
    The K + 1 proposed states, in the data's units (pixels for PushT: (33, 2)).
commands : array_like, shape (K, d_a)
    The K proposed commands, in the data's units (PushT: (32, 2), position goals).
pusher_velocity : array_like, shape (2,), optional
    The pusher's velocity (px/s) at the first state (``PushTEnv.pusher_velocity``). Given, and
    with a model set whose physics is on, d_sim and its groups are scored and returned after the
    other keys: the commands run on a fresh PushT table at the first state. Exact for the
    pusher; with the T-block approximate (a fresh table holds no contact history). Without it,
    the d_sim keys are absent (``Monitor.keys`` never lists them; ``Monitor.channels`` does).

float64 arrays are read in place whatever their strides (C or Fortran order, slices); float32
is converted; any other dtype raises ValueError.

Returns
-------
dict
    ``{"trigger": bool, "u": float, "d_rms": float, ...}``: the trigger first, then every other
    active channel (``Monitor.channels``) in catalogue order: u, d_rms, r_spread, r_state, d_max,
    r_cmd, d_plant (when the plant is on), rz1, rz2, rz3, ra1, ra2, r_pair. ``Monitor.keys`` is
    that order.

Raises
------
ValueError
    Wrong rank or shape, a NaN or Inf, or a wrong dtype, in the words of ``pcid score``, e.g.
    "states have shape (30, 2), the model set needs (K + 1, d_z) = (33, 2)".

Holds the GIL (the monitor's scratch is not shared between threads); use score_batch for many
proposals.)doc";

constexpr const char* kScoreBatchDoc = R"doc(score_batch(states, commands, threads=0) -> dict

Scores N proposals, split over `threads` threads with the GIL released.

Parameters
----------
states : array_like, shape (N, K + 1, d_z)
commands : array_like, shape (N, K, d_a)
    N proposals in the data's units. float64 is read in place; float32 is converted.
threads : int
    Worker threads, 0 = every core (std::thread::hardware_concurrency()). Each worker scores a
    contiguous range with its own copy of the monitor (copies share the model set); the results
    do not depend on the thread count.

Returns
-------
dict of numpy.ndarray
    The keys of ``score`` in the same order: ``"trigger"`` a (N,) bool array, every other active
    channel a (N,) float64 array.

Raises
------
ValueError
    Wrong rank or shape, different N in states and commands, a wrong dtype, or a bad proposal,
    named by its index (the lowest bad one): "proposal 17: states hold a non-finite value (NaN or
    Inf)".)doc";

// "<pcid.Monitor d_z=2 d_a=2 K=32 H=4 members=5 plant=on>"
std::string MonitorRepr(const PyMonitor& p) {
  const pe::ProposalShape& s = p.monitor().shape();
  return "<pcid.Monitor d_z=" + std::to_string(s.state_dim) +
         " d_a=" + std::to_string(s.command_dim) + " K=" + std::to_string(s.horizon) +
         " H=" + std::to_string(s.history) +
         " members=" + std::to_string(p.models().ensemble.size()) +
         " plant=" + (p.models().plant.enabled ? "on" : "off") + ">";
}

}  // namespace

// The Monitor class: load, shape and channel properties, score, score_batch, copies.
void BindMonitor(py::module_& m) {
  py::class_<PyMonitor>(m, "Monitor", R"doc(A loaded model set that scores proposals online.

Made with ``Monitor.load(path)`` (or ``Monitor(path)``) from a model file written by ``pcid run``
or ``pcid.run``. The model set is shared and immutable: ``copy.copy(monitor)`` is cheap and the
copies may be used in different threads at once (one monitor must not be used by two threads at
once, but score() holds the GIL, so that only matters to C++).)doc")
      .def(py::init(
               [](py::handle path, bool d_consist) { return PyMonitor::Load(path, d_consist); }),
           py::arg("path"), py::arg("d_consist") = true,
           "Monitor(path, d_consist=True)\n\nThe same as Monitor.load(path, d_consist).")
      .def_static("load", &PyMonitor::Load, py::arg("path"), py::arg("d_consist") = true,
                  R"doc(load(path, d_consist=True) -> Monitor

Loads a model file (JSON written by ``pcid run``) and validates it whole: every network's shape
against the proposal shape, the trigger's channel, finite c_sr and tau, the format version.

d_consist : bool
    False leaves the direct/composed consistency channel out (it is then absent from channels
    and from the results of score() and score_batch()). Its 69 network calls per proposal are
    more than half of the scoring time: about 9 us per proposal with it, 4 us without, on one
    core of the machine pcid is developed on. Not possible when the trigger reads d_consist.

Raises FileNotFoundError for a missing file and ValueError for a malformed one, with pcid's
message naming the file and the field, or for d_consist=False with a d_consist trigger.)doc")
      .def_property_readonly("shape", &PyMonitor::Shape,
                             "ProposalShape(state_dim, command_dim, horizon, history): d_z, d_a, "
                             "K and H. A proposal has states (K + 1, d_z) and commands (K, d_a).")
      .def_property_readonly("channels", &PyMonitor::Channels,
                             "Tuple of the active channel names in catalogue order (d_plant only "
                             "when the plant is on), 'trigger' among them.")
      .def_property_readonly("keys", &PyMonitor::Keys,
                             "Tuple of the keys of score() and score_batch(), in order: "
                             "'trigger', then the other active channels in catalogue order.")
      .def_property_readonly(
          "tau", [](const PyMonitor& p) { return p.models().tau; },
          "The trigger threshold tau (eq. 17) on the trigger score.")
      .def_property_readonly(
          "trigger_score", [](const PyMonitor& p) { return p.models().trigger_score; },
          "The channel the trigger thresholds (default 'd_max').")
      .def_property_readonly(
          "c_sr", [](const PyMonitor& p) { return p.models().c_sr; },
          "The spread reference c_sr (eq. 12).")
      .def_property_readonly(
          "code_version", [](const PyMonitor& p) { return p.models().code_version; },
          "The pcid code version that wrote the model file.")
      .def("score", &PyMonitor::Score, py::arg("states"), py::arg("commands"),
           py::arg("pusher_velocity") = py::none(), kScoreDoc)
      .def("score_batch", &PyMonitor::ScoreBatch, py::arg("states"), py::arg("commands"),
           py::arg("threads") = 0, kScoreBatchDoc)
      .def("__copy__", [](const PyMonitor& p) { return PyMonitor(p.monitor()); })
      .def(
          "__deepcopy__", [](const PyMonitor& p, py::handle) { return PyMonitor(p.monitor()); },
          py::arg("memo"))
      .def("__repr__", &MonitorRepr);
}

}  // namespace pcid::python
