// Fuzz target for the zarr v2 reader (eval/data/zarr.h).
//
// Input: the text of a .zarray, a NUL byte, then the bytes of one stored chunk (raw or blosc); no
// NUL means the whole input is the .zarray and the chunk is empty. The .zarray is parsed with
// ParseZarrMetadata and, when it parses, the chunk is decoded with DecodeZarrChunk. Then the same
// two files are written as array `a` of a temporary directory of this process
// (<tmp>/pcid-fuzz-zarr-<pid>/a/.zarray and its first chunk, 0, 0.0 or 0/0; removed at exit) and
// read back with ReadZarrArray, its first row of chunks (max_rows = the chunk rows), so that the
// element decoding and the copy into rows x columns are exercised too (an array of more than one
// chunk per row is missing chunks, a DataError; arrays of more than 2^20 values are not read
// back, see ReadBack).
//
// Normal outcomes: success, or DataError from any of the three calls. Anything else (another
// exception type, a crash, a sanitizer report, a decoded chunk or array of the wrong size) is a
// finding.
#include "eval/data/zarr.h"

#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "eval/data/dataset.h"
#include "eval/data/sha256.h"

namespace {

namespace fs = std::filesystem;

// The process's temporary zarr root, removed when the process exits normally.
struct TempDir {
  fs::path root = fs::temp_directory_path() / ("pcid-fuzz-zarr-" + std::to_string(::getpid()));
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(root, ignored);
  }
};

void Write(const fs::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) std::abort();  // the harness, not the reader, failed
}

void ReadBack(std::string_view zarray, std::string_view chunk,
              const pcid::eval::ZarrMetadata& meta) {
  // The reader allocates rows x columns values before reading a chunk. An array it accepts that
  // needs more than 2^20 of them (8 MiB; the reader's limit is 2^28) would cost each such input a
  // slow allocation, so only smaller arrays and those the reader must refuse are read back.
  const std::int64_t rows = std::min(meta.shape[0], meta.chunks[0]), cols = meta.cols();
  if (cols > 0 && rows > (std::int64_t{1} << 20) / cols && rows <= (std::int64_t{1} << 28) / cols) {
    return;
  }
  static const TempDir dir;
  const fs::path array = dir.root / "a";
  fs::remove_all(array);
  fs::create_directories(array);
  Write(array / ".zarray", zarray);
  fs::path chunk_path = array / "0";
  if (meta.shape.size() == 2) {
    if (meta.separator == "/") fs::create_directories(array / "0");
    chunk_path = array / ("0" + meta.separator + "0");
  }
  Write(chunk_path, chunk);
  pcid::eval::Sha256 hash;
  try {
    const pcid::eval::ZarrArray a =
        pcid::eval::ReadZarrArray(dir.root.string(), "a", meta.chunks[0], hash);
    if (a.rows_read > meta.shape[0] || a.rows_read > meta.chunks[0] ||
        a.values.size() != static_cast<std::size_t>(a.rows_read * a.cols())) {
      std::abort();
    }
  } catch (const pcid::eval::DataError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  const std::string_view zarray = input.substr(0, nul);
  const std::string_view chunk =
      nul == std::string_view::npos ? std::string_view() : input.substr(nul + 1);
  pcid::eval::ZarrMetadata meta;
  try {
    meta = pcid::eval::ParseZarrMetadata(zarray, "fuzz/.zarray");
  } catch (const pcid::eval::DataError&) {
    return 0;
  }
  std::vector<std::uint8_t> out;
  try {
    pcid::eval::DecodeZarrChunk(chunk, meta, "fuzz/0.0", out);
    // DecodeZarrChunk promises exactly chunk_bytes() bytes; touch them all (ASan checks reads).
    if (out.size() != meta.chunk_bytes()) std::abort();
    unsigned sum = 0;
    for (std::uint8_t b : out) sum += b;
    volatile unsigned sink = sum;
    (void)sink;
  } catch (const pcid::eval::DataError&) {
  }
  ReadBack(zarray, chunk, meta);
  return 0;
}
