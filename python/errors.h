// The Python module's errors: pcid's C++ exceptions as Python ones, and the words its messages
// use for arrays. Internal to the extension _pcid.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <new>
#include <stdexcept>
#include <string>

#include "eval/config/config.h"
#include "eval/data/dataset.h"
#include "eval/protocol/interrupt.h"
#include "eval/runner/import_scores.h"

namespace pcid::python {

namespace py = pybind11;
namespace pe = pcid::eval;

// ValueError(message).
[[noreturn]] void ThrowValue(const std::string& message);
// FileNotFoundError(ENOENT, message, path): str() gives "[Errno 2] <message>: '<path>'".
[[noreturn]] void ThrowFileNotFound(const std::string& message, const std::string& path);
[[noreturn]] void ThrowKeyboardInterrupt(const std::string& message);

// Runs f, mapping pcid's C++ exceptions to Python ones: configuration, data, proposal and score
// errors to ValueError (the message names the file, key or field), an interruption to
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
  } catch (const pe::ImportError& e) {
    ThrowValue(e.what());
  } catch (const std::invalid_argument& e) {
    ThrowValue(e.what());
  } catch (const std::bad_alloc&) {
    throw;  // pybind11 maps it to MemoryError
  } catch (const std::exception& e) {
    PyErr_SetString(PyExc_RuntimeError, e.what());
    throw py::error_already_set();
  }
}

// A str or os.PathLike as text (os.fsdecode).
std::string PathText(py::handle path);
// "(33, 2)", "(5,)": an array's shape as NumPy prints it.
std::string ShapeText(const py::array& a);
// "2 dimensions", "1 dimension".
std::string Dimensions(const py::array& a);

}  // namespace pcid::python
