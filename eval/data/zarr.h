// A reader for zarr v2 arrays (https://zarr-specs.readthedocs.io/en/latest/v2/v2.0.html) with the
// subset of the format the diffusion-policy replay buffers use: C order, no filters, chunks either
// uncompressed or blosc-compressed, little- or big-endian integer and float dtypes, 1-D or 2-D,
// and the replay-buffer loader built on it.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "eval/data/dataset.h"
#include "eval/data/sha256.h"

namespace pcid::eval {

// What an array's .zarray says, validated.
struct ZarrMetadata {
  std::vector<std::int64_t> shape;   // as stored (before any row limit)
  std::vector<std::int64_t> chunks;  // chunk shape, same rank
  std::string dtype;                 // e.g. "<f4"
  char kind = 'f';                   // 'f', 'i' or 'u'
  int item_size = 4;                 // bytes per element
  bool swap = false;                 // stored byte order differs from this machine's
  bool blosc = false;                // chunks are blosc-compressed (else raw)
  std::string separator = ".";       // dimension_separator
  std::int64_t cols() const { return shape.size() > 1 ? shape[1] : 1; }
  std::int64_t chunk_cols() const { return chunks.size() > 1 ? chunks[1] : 1; }
  std::size_t chunk_bytes() const;
};

// Parses and validates .zarray text. Throws DataError prefixed with `where` on bad JSON, a zarr
// format other than 2, an unsupported dtype, order, compressor or filter, or a bad shape.
ZarrMetadata ParseZarrMetadata(std::string_view text, const std::string& where);

// Decodes one stored chunk (raw or blosc) into exactly meta.chunk_bytes() bytes in `out`. Throws
// DataError prefixed with `where` on a truncated, corrupt or wrongly sized chunk.
void DecodeZarrChunk(std::string_view stored, const ZarrMetadata& meta, const std::string& where,
                     std::vector<std::uint8_t>& out);

struct ZarrArray {
  ZarrMetadata meta;
  std::int64_t rows_read = 0;  // rows decoded (<= shape[0])
  std::vector<double> values;  // rows_read x cols, row-major
  std::int64_t cols() const { return meta.cols(); }
};

// Reads the first min(max_rows, shape[0]) rows of the array in directory `dir` under `root`.
// Every file read is fed to `hash` (its path relative to `root` first). Throws DataError naming
// the file on a missing or malformed .zarray or chunk (pcid never substitutes fill_value for an
// absent chunk).
ZarrArray ReadZarrArray(const std::string& root, const std::string& dir, std::int64_t max_rows,
                        Sha256& hash);

// The replay buffer: state and action arrays (frames x columns) cut into episodes by
// meta/episode_ends; states and commands are the configured columns.
Dataset LoadZarrReplay(const std::string& path, const LoadOptions& options);

}  // namespace pcid::eval
