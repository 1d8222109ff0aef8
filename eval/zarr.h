// A reader for zarr v2 arrays (https://zarr-specs.readthedocs.io/en/latest/v2/v2.0.html) with the
// subset of the format the diffusion-policy replay buffers use: C order, no filters, chunks either
// uncompressed or blosc-compressed, little- or big-endian integer and float dtypes, 1-D or 2-D.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "eval/sha256.h"

namespace pcid::eval {

struct ZarrArray {
  std::vector<std::int64_t> shape;   // as stored in .zarray (before any row limit)
  std::vector<std::int64_t> chunks;  // chunk shape
  std::string dtype;                 // e.g. "<f4"
  std::int64_t rows_read = 0;        // rows decoded (<= shape[0])
  std::vector<double> values;        // rows_read x (shape[1] or 1), row-major
  std::int64_t cols() const { return shape.size() > 1 ? shape[1] : 1; }
};

// Reads the first min(max_rows, shape[0]) rows of the array in directory `dir`. Every file read is
// fed to `hash` (its path relative to `root` first). Throws DataError naming the file on a missing
// or malformed .zarray, an unsupported dtype/order/compressor/filter, a missing, truncated or
// corrupt chunk, or a decoded size that does not match the chunk shape.
ZarrArray ReadZarrArray(const std::string& root, const std::string& dir, std::int64_t max_rows,
                        Sha256& hash);

}  // namespace pcid::eval
