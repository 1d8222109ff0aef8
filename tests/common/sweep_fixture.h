// The sweep both the sweep-file tests (tests/runner) and the sweep runs (tests/e2e) use: a small
// rerun-protocol base config, and a sweep file of three runs over it.
#pragma once

#include <string>

#include "tests/common/test_util.h"

namespace pcid::testing {

// A small run (the style of resume_test.cc), rerun protocol so that base_window_id is set.
inline const std::string kSweepBase =
    SmallRunConfig("seed = 5\nnum_threads = 1\n", "name = \"rerun\"\n");

// Three runs: hypothesis "text" for seeds 0 and 1, "scales" for seed 0 alone.
inline constexpr const char* kSweepFile = R"(
config = "base.toml"
seeds = "0..1"
[[axis]]
name = "hypothesis"
variants = [
  { name = "text" },
  { name = "scales", seeds = [0], overrides = { "compat.scale_differences" = "concatenated" } },
]
[slurm]
partition = "debug"
time = "00:05:00"
mem = "1G"
)";

}  // namespace pcid::testing
