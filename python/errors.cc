#include "python/errors.h"

#include <cerrno>

namespace pcid::python {

[[noreturn]] void ThrowValue(const std::string& message) { throw py::value_error(message); }

[[noreturn]] void ThrowFileNotFound(const std::string& message, const std::string& path) {
  PyErr_SetObject(PyExc_FileNotFoundError, py::make_tuple(ENOENT, message, path).ptr());
  throw py::error_already_set();
}

[[noreturn]] void ThrowKeyboardInterrupt(const std::string& message) {
  PyErr_SetString(PyExc_KeyboardInterrupt, message.c_str());
  throw py::error_already_set();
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

}  // namespace pcid::python
