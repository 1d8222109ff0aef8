// Small zarr v2 arrays and replay buffers written with libblosc, for the tests of the readers and
// of whole runs on zarr input.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pcid::testing {

// Writes a zarr v2 array `name` under `root` with C order; dtype "<f4", "<f8" or "<i8"; chunks
// compressed with blosc/zstd when `compress`, raw otherwise.
void WriteZarrArray(const std::string& root, const std::string& name,
                    const std::vector<double>& values, const std::vector<std::int64_t>& shape,
                    const std::vector<std::int64_t>& chunks, const std::string& dtype,
                    bool compress = true);

// Writes a replay buffer of the given episodes (frames x (x, y)) for state and action.
void WriteReplay(const std::string& root, const std::vector<std::vector<double>>& states,
                 const std::vector<std::vector<double>>& actions);

}  // namespace pcid::testing
