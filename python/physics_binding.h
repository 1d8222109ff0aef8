// The PushT physics in the pcid Python module: `_pcid.PushTTable`, the C++ PushTEnv (pcid.PushTEnv
// wraps it with gymnasium's reset/step API, python/pcid/physics.py).
#pragma once

#include <pybind11/pybind11.h>

namespace pcid::python {

void BindPhysics(pybind11::module_& m);

}  // namespace pcid::python
