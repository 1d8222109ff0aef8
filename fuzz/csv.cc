// Fuzz target for the LeRobot-style CSV reader (eval/data/csv.h).
//
// Input: CSV text. It is parsed twice with ParseCsv: with the default LoadOptions (the PushT
// columns episode_index, frame_index, observation.state.0/1, action.0/1; min_frames 33) and with
// options that reach more of the reader on small inputs (min_frames 2, max_frames 50, no frame
// column, the state columns in the other order).
//
// Normal outcomes: a Dataset, or DataError. Anything else (another exception type, a crash, a
// sanitizer report, a Dataset whose episodes break the documented shape) is a finding.
#include "eval/data/csv.h"

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "eval/data/dataset.h"

namespace {

void Parse(std::string_view text, const pcid::eval::LoadOptions& options) {
  pcid::eval::Dataset d;
  try {
    d = pcid::eval::ParseCsv(text, "fuzz.csv", options);
  } catch (const pcid::eval::DataError&) {
    return;
  }
  const auto dz = static_cast<int>(options.csv_state_columns.size());
  const auto da = static_cast<int>(options.csv_action_columns.size());
  if (d.state_dim != dz || d.command_dim != da || d.frames_read > options.max_frames) std::abort();
  for (const pcid::eval::Episode& e : d.episodes) {
    if (e.z.cols() != dz || e.a.cols() != da || e.z.rows() != e.a.rows() ||
        e.frames() < options.min_frames || !e.z.allFinite() || !e.a.allFinite()) {
      std::abort();
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  static const pcid::eval::LoadOptions defaults;
  static const pcid::eval::LoadOptions small = [] {
    pcid::eval::LoadOptions o;
    o.min_frames = 2;
    o.max_frames = 50;
    o.csv_frame_column = "";
    o.csv_state_columns = {"observation.state.1", "observation.state.0"};
    return o;
  }();
  Parse(text, defaults);
  Parse(text, small);
  return 0;
}
