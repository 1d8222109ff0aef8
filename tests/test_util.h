// Helpers shared by tests: temporary folders, small zarr v2 arrays written with libblosc, and the
// location of the real PushT data.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pcid::testing {

// A fresh empty directory under the system temp folder.
std::string MakeTempDir(const std::string& stem);

// Writes a zarr v2 array `name` under `root` with C order; dtype "<f4", "<f8" or "<i8"; chunks
// compressed with blosc/zstd when `compress`, raw otherwise.
void WriteZarrArray(const std::string& root, const std::string& name,
                    const std::vector<double>& values, const std::vector<std::int64_t>& shape,
                    const std::vector<std::int64_t>& chunks, const std::string& dtype,
                    bool compress = true);

// Writes a replay buffer of the given episodes (frames x (x, y)) for state and action.
void WriteReplay(const std::string& root, const std::vector<std::vector<double>>& states,
                 const std::vector<std::vector<double>>& actions);

// The real PushT data folder (PCID_DATA_DIR or the shared folder beside the checkout), or "" when
// it is absent.
std::string RealDataDir();

void WriteText(const std::string& path, const std::string& text);

// A small full run on the embedded simulator (30 episodes, a few windows per cell, capped fits,
// 50 bootstrap replicates) as config text: `top_level` is TOML keys before the first table (e.g.
// "seed = 5\n"), `protocol` extra keys of its [protocol] table (e.g. "name = \"rerun\"\n").
std::string SmallRunConfig(const std::string& top_level, const std::string& protocol = "");

}  // namespace pcid::testing

#define PCID_REQUIRE_REAL_DATA(dir)                                                \
  const std::string dir = ::pcid::testing::RealDataDir();                          \
  if (dir.empty()) {                                                               \
    GTEST_SKIP() << "real PushT data not found (set PCID_DATA_DIR or place it at " \
                    "../shared/data/pusht beside the checkout); skipping";         \
  }
