// The Monitor class of the Python module: a loaded model set that scores one proposal (score)
// or N of them split over threads with the GIL released (score_batch), each thread with its own
// copy of the monitor. Errors on proposals use the words of `pcid score` (CheckProposal).
#pragma once

#include <pybind11/pybind11.h>

namespace pcid::python {

// The ProposalShape named tuple (state_dim, command_dim, horizon, history).
pybind11::object& ShapeType();

void BindMonitor(pybind11::module_& m);

}  // namespace pcid::python
