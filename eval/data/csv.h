// The LeRobot-style CSV reader: one row per frame, a header naming the columns, each episode's
// rows contiguous with consecutive ids and frame indices 0, 1, 2, ... States and commands are the
// columns LoadOptions names (csv_state_columns, csv_action_columns), in that order.
#pragma once

#include <string>
#include <string_view>

#include "eval/data/dataset.h"

namespace pcid::eval {

// Parses CSV text; `where` (the file name) prefixes every error as "<where>:<line>: ...".
// The returned Dataset has no source or sha256 set.
Dataset ParseCsv(std::string_view text, const std::string& where, const LoadOptions& options);

// Reads and parses a file, fingerprinting its bytes.
Dataset LoadCsv(const std::string& path, const LoadOptions& options);

}  // namespace pcid::eval
