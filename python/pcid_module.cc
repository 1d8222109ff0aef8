// _pcid: the pybind11 extension behind the Python package `pcid` (python/pcid/__init__.py).
//
//   Monitor        Monitor::Load / Score over NumPy arrays (one proposal, or N of them split over
//                  threads with the GIL released, each thread with its own copy of the monitor)
//   run            ExecuteRun with the CLI's options and dotted-key overrides, Ctrl-C ->
//   KeyboardInterrupt config_text    the effective configuration those options give, as TOML
//   simulate       the embedded PushT pusher simulator's episodes, as arrays
//   catalogue      the channel catalogue
//
// Arrays: float64 arrays that are aligned, in native byte order and with positive strides that
// are whole multiples of 8 bytes are read in place (an Eigen map with the array's strides, no
// copy); float32 arrays, byte-swapped float64 arrays and other layouts are converted to a float64
// copy first; any other dtype is a ValueError. Errors on proposals use the words of `pcid score`
// (CheckProposal).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <signal.h>
#include <toml++/toml.h>

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "eval/config/config.h"
#include "eval/data/dataset.h"
#include "eval/data/simulator.h"
#include "eval/monitor/channel_catalogue.h"
#include "eval/monitor/channels.h"
#include "eval/monitor/monitor.h"
#include "eval/protocol/interrupt.h"
#include "eval/runner/run_lifecycle.h"
#include "pcid_version.h"
#include "python/physics_binding.h"
#include "stats/parallel.h"

namespace py = pybind11;
namespace pe = pcid::eval;

namespace {

// ---- errors ----------------------------------------------------------------------------------

[[noreturn]] void ThrowValue(const std::string& message) { throw py::value_error(message); }

// FileNotFoundError(ENOENT, message, path): str() gives "[Errno 2] <message>: '<path>'".
[[noreturn]] void ThrowFileNotFound(const std::string& message, const std::string& path) {
  PyErr_SetObject(PyExc_FileNotFoundError, py::make_tuple(ENOENT, message, path).ptr());
  throw py::error_already_set();
}

[[noreturn]] void ThrowKeyboardInterrupt(const std::string& message) {
  PyErr_SetString(PyExc_KeyboardInterrupt, message.c_str());
  throw py::error_already_set();
}

// Runs f, mapping pcid's C++ exceptions to Python ones: configuration, data and proposal errors
// to ValueError (the message names the file, key or field), an interruption to
// KeyboardInterrupt, anything else to RuntimeError. Python exceptions pass through.
template <typename F>
auto Translate(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const py::error_already_set&) {
    throw;
  } catch (const py::builtin_exception&) {
    throw;
  } catch (const pe::Interruption& e) {
    ThrowKeyboardInterrupt(e.what());
  } catch (const pe::ConfigError& e) {
    ThrowValue(std::string("config error: ") + e.what());
  } catch (const pe::DataError& e) {
    ThrowValue(std::string("data error: ") + e.what());
  } catch (const std::invalid_argument& e) {
    ThrowValue(e.what());
  } catch (const std::bad_alloc&) {
    throw;  // pybind11 maps it to MemoryError
  } catch (const std::exception& e) {
    PyErr_SetString(PyExc_RuntimeError, e.what());
    throw py::error_already_set();
  }
}

std::string PathText(py::handle path) {
  static py::object* const fsdecode = new py::object(py::module_::import("os").attr("fsdecode"));
  return (*fsdecode)(path).cast<std::string>();
}

std::string ShapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) {
    if (d) s += ", ";
    s += std::to_string(a.shape(d));
  }
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string Dimensions(const py::array& a) {
  return std::to_string(a.ndim()) + (a.ndim() == 1 ? " dimension" : " dimensions");
}

// ---- arrays ----------------------------------------------------------------------------------

// Whether Eigen can read `a` (float64, native byte order) in place: aligned, and every stride
// positive and a whole number of doubles, except along length-1 axes (never stepped) and, when
// `first_axis_free`, along the first axis (proposals are addressed one by one).
bool Mappable(const py::array& a, bool first_axis_free) {
  if (!(a.flags() & py::detail::npy_api::NPY_ARRAY_ALIGNED_)) return false;
  for (py::ssize_t d = first_axis_free ? 1 : 0; d < a.ndim(); ++d) {
    if (a.shape(d) <= 1) continue;
    const py::ssize_t s = a.strides(d);
    if (s <= 0 || s % static_cast<py::ssize_t>(sizeof(double)) != 0) return false;
  }
  return true;
}

// `obj` as a float64 array Eigen can read in place: `obj` itself when it already is one (no
// copy), else a converted float64 copy (float32, byte-swapped float64, zero or negative strides,
// unaligned data, array-likes). Other dtypes raise ValueError naming the dtype.
py::array AsFloat64(py::handle obj, const char* what, bool first_axis_free) {
  py::array a;
  if (py::isinstance<py::array>(obj)) {
    a = py::reinterpret_borrow<py::array>(obj);
  } else {
    static py::object* const asarray = new py::object(py::module_::import("numpy").attr("asarray"));
    try {
      a = (*asarray)(obj);
    } catch (py::error_already_set& e) {
      if (!e.matches(PyExc_ValueError) && !e.matches(PyExc_TypeError)) throw;
      ThrowValue(std::string(what) + " cannot be read as an array: " + e.what());
    }
  }
  if (py::array_t<double>::check_(a) && Mappable(a, first_axis_free)) return a;
  const py::dtype dt = a.dtype();
  if (dt.kind() != 'f' || (dt.itemsize() != 4 && dt.itemsize() != 8)) {
    ThrowValue(std::string(what) + " have dtype " + py::str(py::handle(dt)).cast<std::string>() +
               "; float64 or float32 arrays are accepted");
  }
  auto converted = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!converted) ThrowValue(std::string(what) + " cannot be converted to float64");
  return converted;
}

using StridedMap =
    Eigen::Map<const Eigen::MatrixXd, 0, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>>;

// A rows x cols block at `data` whose rows are `row_stride` bytes apart and whose columns are
// `col_stride` bytes apart (a NumPy (rows, cols) array's strides). Eigen's matrices are
// column-major: its inner stride is the step from one row to the next within a column, its outer
// stride the step from one column to the next, in doubles. A C-contiguous (K + 1, d_z) array has
// byte strides (8 d_z, 8), so inner stride d_z and outer stride 1. Length-1 axes are never
// stepped; they get a positive placeholder, since Eigen reads a zero stride as "the default".
StridedMap View(const void* data, py::ssize_t rows, py::ssize_t cols, py::ssize_t row_stride,
                py::ssize_t col_stride) {
  const py::ssize_t d = static_cast<py::ssize_t>(sizeof(double));
  const Eigen::Index inner = rows > 1 ? row_stride / d : 1;
  const Eigen::Index outer = cols > 1 ? col_stride / d : std::max<Eigen::Index>(1, rows * inner);
  return StridedMap(static_cast<const double*>(data), rows, cols,
                    Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>(outer, inner));
}

StridedMap View2(const py::array& a) {
  return View(a.data(), a.shape(0), a.shape(1), a.strides(0), a.strides(1));
}

// ---- the monitor -----------------------------------------------------------------------------

py::object& ShapeType() {
  static py::object* const type = new py::object(
      py::module_::import("collections")
          .attr("namedtuple")("ProposalShape",
                              py::make_tuple("state_dim", "command_dim", "horizon", "history"),
                              py::arg("module") = "pcid"));
  return *type;
}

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

// For the tests: whether the monitor would read `a` (a 2-D array) in place, and the matrix it
// reads.
py::tuple ViewInfo(py::handle obj) {
  const py::array a = AsFloat64(obj, "array", false);
  if (a.ndim() != 2) ThrowValue("array must have 2 dimensions");
  const pe::ConstMatrixView view(View2(a));
  const bool in_place = a.ptr() == obj.ptr() && view.data() == a.data();
  py::array_t<double> seen({a.shape(0), a.shape(1)});
  auto m = seen.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    for (py::ssize_t j = 0; j < a.shape(1); ++j) m(i, j) = view(i, j);
  }
  return py::make_tuple(in_place, seen);
}

// ---- runs ------------------------------------------------------------------------------------

bool OnMainThread() {
  static py::object* const threading = new py::object(py::module_::import("threading"));
  return threading->attr("current_thread")().is(threading->attr("main_thread")());
}

// pcid's SIGINT / SIGTERM handler for the duration of a run (from the main thread only: Python
// owns signal handling there); the previous handlers are saved and put back.
class InterruptScope {
 public:
  InterruptScope() : active_(OnMainThread()) {
    if (!active_) return;
    sigaction(SIGINT, nullptr, &old_int_);
    sigaction(SIGTERM, nullptr, &old_term_);
    pe::SetInterrupted(false);
    pe::InstallInterruptHandler();
  }
  ~InterruptScope() { Restore(); }
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

  void Restore() {
    if (!active_) return;
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
    active_ = false;
  }

 private:
  bool active_;
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

// One scalar Python value as TOML, handed to `sink`: bool, int (or an integer-like such as
// numpy.int64), float, str or os.PathLike. False when `v` is none of those.
template <typename Sink>
bool EmitTomlScalar(py::handle v, const std::string& key, Sink&& sink) {
  PyObject* p = v.ptr();
  if (PyBool_Check(p)) {
    sink(p == Py_True);
  } else if (PyFloat_Check(p)) {
    sink(PyFloat_AsDouble(p));
  } else if (PyLong_Check(p) || (PyIndex_Check(p) && !py::isinstance<py::array>(v))) {
    py::object index = py::reinterpret_steal<py::object>(PyNumber_Index(p));
    if (!index) throw py::error_already_set();
    int overflow = 0;
    const long long x = PyLong_AsLongLongAndOverflow(index.ptr(), &overflow);
    if (overflow != 0) {
      ThrowValue("overrides: " + key + ": " + py::repr(v).cast<std::string>() +
                 " does not fit a 64-bit integer");
    }
    sink(static_cast<std::int64_t>(x));
  } else if (PyUnicode_Check(p) || PyObject_HasAttrString(p, "__fspath__")) {
    sink(PathText(v));
  } else {
    return false;
  }
  return true;
}

[[noreturn]] void ThrowNotTomlValue(py::handle v, const std::string& key) {
  ThrowValue("overrides: " + key + ": a value of type " +
             py::str(v.get_type().attr("__name__")).cast<std::string>() +
             " is not a config value (use bool, int, float, str or a list of them)");
}

// One Python value as TOML, handed to `sink`: a scalar, or a list / tuple / 1-D array of them.
template <typename Sink>
void EmitToml(py::handle v, const std::string& key, Sink&& sink) {
  if (EmitTomlScalar(v, key, sink)) return;
  PyObject* p = v.ptr();
  if (!PyList_Check(p) && !PyTuple_Check(p) && !py::isinstance<py::array>(v)) {
    ThrowNotTomlValue(v, key);
  }
  const py::object items =
      py::isinstance<py::array>(v) ? v.attr("tolist")() : py::reinterpret_borrow<py::object>(v);
  toml::array arr;
  for (py::handle item : items) {
    if (!EmitTomlScalar(item, key + " (element)",
                        [&](auto&& x) { arr.push_back(std::forward<decltype(x)>(x)); })) {
      ThrowNotTomlValue(item, key + " (element)");
    }
  }
  sink(std::move(arr));
}

// Appends `value` to `out` as (dotted key, TOML text) pairs: a scalar or a list as one pair, a
// dict as one pair per entry, its keys under `dotted`.
void AddOverride(const std::string& dotted, py::handle value, pe::ConfigOverrides& out) {
  if (PyDict_Check(value.ptr())) {
    for (auto [k, v] : py::reinterpret_borrow<py::dict>(value)) {
      if (!PyUnicode_Check(k.ptr())) ThrowValue("overrides: " + dotted + ": keys must be str");
      AddOverride(dotted + "." + k.cast<std::string>(), v, out);
    }
    return;
  }
  if (value.is_none()) ThrowValue("overrides: " + dotted + ": None is not a config value");
  std::ostringstream text;
  EmitToml(value, dotted, [&](auto&& x) {
    using T = std::decay_t<decltype(x)>;
    if constexpr (std::is_same_v<T, toml::array>) {
      text << x;
    } else {
      text << toml::value<T>(std::forward<decltype(x)>(x));
    }
  });
  out.emplace_back(dotted, text.str());
}

// The CLI's `pcid run` options: a config file (or the built-in default), then `overrides`
// (dotted keys), then the named options, each one a key of the config (data.path, db, seed,
// protocol.name). Overrides go through TOML text and ParseConfig, so every key and value is
// checked as in a file.
pe::Config MakeConfig(py::handle config, py::handle data, py::handle db, py::handle seed,
                      py::handle protocol, py::handle overrides) {
  pe::Config c;
  if (config.is_none()) {
    c = pe::DefaultConfig();
  } else {
    const std::string path = PathText(config);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
      ThrowFileNotFound(path + ": cannot open config file", path);
    }
    c = pe::LoadConfigFile(path);
  }
  pe::ConfigOverrides edits;
  if (!overrides.is_none()) {
    if (!PyDict_Check(overrides.ptr())) {
      ThrowValue("overrides must be a dict of dotted keys to values, e.g. {\"seed\": 3}");
    }
    for (auto [k, v] : py::reinterpret_borrow<py::dict>(overrides)) {
      if (!PyUnicode_Check(k.ptr())) {
        ThrowValue("overrides: keys must be str, not " +
                   py::str(k.get_type().attr("__name__")).cast<std::string>());
      }
      AddOverride(k.cast<std::string>(), v, edits);
    }
  }
  const auto named = [&](const char* key, py::handle v, bool path) {
    if (!v.is_none()) AddOverride(key, path ? py::str(PathText(v)) : v, edits);
  };
  named("data.path", data, true);
  named("db", db, true);
  named("seed", seed, false);
  named("protocol.name", protocol, false);
  if (edits.empty()) return c;
  return pe::ApplyOverrides(c, edits, "pcid.run arguments");
}

std::int64_t Run(py::handle config, py::handle data, py::handle db, py::handle seed,
                 py::handle protocol, py::handle overrides, bool quiet) {
  return Translate([&]() -> std::int64_t {
    const pe::Config c = MakeConfig(config, data, db, seed, protocol, overrides);
    std::ostream null_log(nullptr);  // discards everything
    std::ostream& log = quiet ? null_log : std::clog;
    InterruptScope scope;
    std::int64_t run_id = 0;
    try {
      py::gil_scoped_release release;
      run_id = pe::ExecuteRun(c, log);
    } catch (const std::exception& e) {
      // An interruption reaches here as Interruption (possibly carried through a worker thread);
      // the run is already marked failed.
      if (dynamic_cast<const pe::Interruption*>(&e) || pe::Interrupted()) {
        pe::SetInterrupted(false);
        scope.Restore();
        ThrowKeyboardInterrupt(std::string(e.what()) + "; the run is marked failed in " + c.db);
      }
      throw;
    }
    if (pe::Interrupted()) {
      // The signal came as the run completed: hand it to Python's own handler.
      pe::SetInterrupted(false);
      scope.Restore();
      PyErr_SetInterrupt();
    }
    return run_id;
  });
}

std::string ConfigText(py::handle config, py::handle data, py::handle db, py::handle seed,
                       py::handle protocol, py::handle overrides) {
  return Translate(
      [&] { return pe::ToToml(MakeConfig(config, data, db, seed, protocol, overrides)); });
}

// ---- simulator and catalogue -----------------------------------------------------------------

py::array_t<double> ToArray(const Eigen::MatrixXd& m) {
  py::array_t<double> out({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  auto o = out.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) o(i, j) = m(i, j);
  }
  return out;
}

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

constexpr const char* kRunDoc =
    R"doc(run(config=None, data=None, db=None, seed=None, protocol=None, overrides=None, quiet=False) -> int

Runs the evaluation protocol, as ``pcid run`` does, and returns the run id.

Parameters
----------
config : str or os.PathLike, optional
    A TOML configuration file (``pcid run --config``); default the built-in configs/pusht.toml.
data : str or os.PathLike, optional
    A .zarr directory, .csv or .hdf5 file (``--data``, key ``data.path``); default the embedded
    simulator.
db : str or os.PathLike, optional
    The results database (``--db``, key ``db``; default results.sqlite).
seed : int, optional
    The run seed (``--seed``, key ``seed``).
protocol : str, optional
    "fixed" or "rerun" (``--protocol``, key ``protocol.name``).
overrides : dict, optional
    Dotted config keys to values, e.g. ``{"protocol.windows_per_cell": 20, "seed": 3}`` (a dict
    value sets keys of that section). Applied after the config file and before the named
    options above, by writing TOML text and parsing it again, so every key and value is checked
    as in a file.
quiet : bool
    No progress lines (otherwise on stderr, as the CLI prints them).

The fitted model set is saved beside the database (``<db>.run<ID>.model.json``, or the
``model_out`` key); load it with ``Monitor.load``.

Raises
------
FileNotFoundError
    The config file does not exist.
ValueError
    A configuration error (an unknown key or a bad value, named) or a data error (naming the
    file); a run that had begun is marked failed with the message.
KeyboardInterrupt
    Ctrl-C or SIGTERM: while the call runs, pcid's own handler is installed (the previous ones are
    put back afterwards) and the run stops at its next safe point, is marked failed ("interrupted
    by signal") and then this is raised. A second signal ends the process at once, as in the CLI.
    Handlers are only installed when called from the main thread.

The GIL is released during the run.)doc";

// "<pcid.Monitor d_z=2 d_a=2 K=32 H=4 members=5 plant=on>"
std::string MonitorRepr(const PyMonitor& p) {
  const pe::ProposalShape& s = p.monitor().shape();
  return "<pcid.Monitor d_z=" + std::to_string(s.state_dim) +
         " d_a=" + std::to_string(s.command_dim) + " K=" + std::to_string(s.horizon) +
         " H=" + std::to_string(s.history) +
         " members=" + std::to_string(p.models().ensemble.size()) +
         " plant=" + (p.models().plant.enabled ? "on" : "off") + ">";
}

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

// The module's functions: run, config_text, default_config, simulate, catalogue.
void BindFunctions(py::module_& m) {
  m.def("run", &Run, py::arg("config") = py::none(), py::arg("data") = py::none(),
        py::arg("db") = py::none(), py::arg("seed") = py::none(), py::arg("protocol") = py::none(),
        py::arg("overrides") = py::none(), py::arg("quiet") = false, kRunDoc);
  m.def(
      "config_text", &ConfigText, py::arg("config") = py::none(), py::arg("data") = py::none(),
      py::arg("db") = py::none(), py::arg("seed") = py::none(), py::arg("protocol") = py::none(),
      py::arg("overrides") = py::none(),
      R"doc(config_text(config=None, data=None, db=None, seed=None, protocol=None, overrides=None) -> str

The effective configuration ``run`` would use with these arguments, as TOML (every key), without
running anything. Raises what ``run`` raises for a bad config.)doc");
  m.def(
      "default_config", [] { return std::string(pe::DefaultConfigText()); },
      "default_config() -> str\n\nThe built-in default configuration (configs/pusht.toml) as TOML "
      "text, with every key explained.");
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
        "equation, table1_row, supports, does_not_establish, diagnostic_vector, binary, "
        "paper_auc, paper_ap), in catalogue order.");
  m.def("_view_info", &ViewInfo, py::arg("array"),
        "_view_info(array) -> (bool, numpy.ndarray)\n\nFor tests: (read_in_place, matrix_as_read) "
        "for a 2-D array as score() reads it.");
}

}  // namespace

PYBIND11_MODULE(_pcid, m) {
  m.doc() =
      "pcid's C++ core: Monitor (online scoring of proposals), run (the evaluation protocol), "
      "config_text, simulate, catalogue. Use the package `pcid`, which re-exports these.";
  // Every docstring starts with its own signature line (pybind11's would show py::handle types).
  py::options options;
  options.disable_function_signatures();
  m.attr("code_version") = kPcidCodeVersion;
  m.attr("ProposalShape") = ShapeType();
  {
    py::tuple g(0);
    const std::vector<std::string> names = DiagnosticVector();
    g = py::tuple(names.size());
    for (std::size_t i = 0; i < names.size(); ++i) g[i] = names[i];
    m.attr("DIAGNOSTIC_VECTOR") = g;
  }

  BindMonitor(m);
  BindFunctions(m);
  pcid::python::BindPhysics(m);
}
