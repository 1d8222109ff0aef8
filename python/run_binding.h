// The Python module's runs: run (ExecuteRun with the CLI's options and dotted-key overrides,
// Ctrl-C -> KeyboardInterrupt), config_text (the effective configuration those options give, as
// TOML) and default_config.
#pragma once

#include <pybind11/pybind11.h>

namespace pcid::python {

void BindRun(pybind11::module_& m);

}  // namespace pcid::python
