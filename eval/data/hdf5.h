// The HDF5 reader for robomimic's layout (https://robomimic.github.io/docs/datasets/overview.html),
// through the HDF5 C library:
//
//   data/                        group; every member is a demo group (attributes are ignored)
//     demo_<i>/                  one episode, i a non-negative integer written without leading
//       obs/<key>                  zeros; float32 or float64, frames x k (a 1-D dataset is k = 1)
//       <hdf5_action_key>        float32 or float64, frames x d ("actions" by default)
//
// Episodes come in numeric order of <i> (demo_2 before demo_10) and an episode's id is its <i>.
// The state is the concatenation, in the listed order, of the columns of every hdf5_state_keys
// dataset; the command is the action dataset's columns, or those hdf5_action_columns selects. Other
// members of a demo group (rewards, dones, next_obs, states, ...) are not read.
//
// Members of `data` that are not groups named demo_<integer> are errors, not skipped: robomimic
// writes nothing else there (its `mask` group of filter keys sits at the root), so another name is
// a mistake that silently dropping would hide. Every member is checked, also past the frame budget.
//
// Only the first max_frames frames are read: demos after the budget is used are not opened and the
// last demo read is cut (a dataset claiming more rows than that costs nothing). Each dataset may
// have at most 64 columns. The fingerprint is the SHA-256 of the file's bytes.
//
// Throws DataError "<file>: <group or dataset inside it>: <problem>" for: a file that is not HDF5;
// no group `data` or no demo_<i> group in it; a member of `data` that is not a demo_<i> group; a
// missing `obs` group, obs key or action dataset; a dataset that is not 1-D or 2-D, has no or too
// many columns, or whose type is not float32/float64 (integers included); obs keys and actions of
// different frame counts within a demo; a dataset whose column count differs from the first demo's;
// an action column out of range; an unreadable file or dataset (truncated, corrupt, or compressed
// with a filter this HDF5 lacks; HDF5's own innermost reason is appended); and whatever
// FinishDataset rejects (non-finite values).
//
// HDF5's automatic error printing is switched off for the duration of the call (and restored).
#pragma once

#include <string>

#include "eval/data/dataset.h"

namespace pcid::eval {

Dataset LoadHdf5(const std::string& path, const LoadOptions& options);

}  // namespace pcid::eval
