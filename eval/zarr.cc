#include "eval/zarr.h"

#include <blosc.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "eval/dataset.h"

namespace pcid::eval {
namespace {

namespace fs = std::filesystem;

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw DataError(p.string() + ": cannot open file");
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw DataError(p.string() + ": read error");
  return data;
}

struct DType {
  char kind;  // 'f', 'i', 'u'
  int size;
  bool swap;  // stored byte order differs from this machine's
};

DType ParseDType(const std::string& s, const std::string& where) {
  if (s.size() < 3 || (s[0] != '<' && s[0] != '>' && s[0] != '|')) {
    throw DataError(where + ": unsupported dtype '" + s + "'");
  }
  DType d{s[1], std::atoi(s.c_str() + 2), false};
  const bool ok = (d.kind == 'f' && (d.size == 4 || d.size == 8)) ||
                  ((d.kind == 'i' || d.kind == 'u') &&
                   (d.size == 1 || d.size == 2 || d.size == 4 || d.size == 8));
  if (!ok) throw DataError(where + ": unsupported dtype '" + s + "' (need f4, f8 or an integer)");
  const bool little = std::endian::native == std::endian::little;
  d.swap = d.size > 1 && ((s[0] == '<' && !little) || (s[0] == '>' && little));
  return d;
}

double Decode(const std::uint8_t* p, const DType& d) {
  std::uint8_t b[8];
  std::memcpy(b, p, static_cast<std::size_t>(d.size));
  if (d.swap) std::reverse(b, b + d.size);
  switch (d.kind) {
    case 'f':
      if (d.size == 4) {
        float f;
        std::memcpy(&f, b, 4);
        return f;
      } else {
        double x;
        std::memcpy(&x, b, 8);
        return x;
      }
    case 'i':
      switch (d.size) {
        case 1:
          return static_cast<std::int8_t>(b[0]);
        case 2: {
          std::int16_t x;
          std::memcpy(&x, b, 2);
          return x;
        }
        case 4: {
          std::int32_t x;
          std::memcpy(&x, b, 4);
          return x;
        }
        default: {
          std::int64_t x;
          std::memcpy(&x, b, 8);
          return static_cast<double>(x);
        }
      }
    default:
      switch (d.size) {
        case 1:
          return b[0];
        case 2: {
          std::uint16_t x;
          std::memcpy(&x, b, 2);
          return x;
        }
        case 4: {
          std::uint32_t x;
          std::memcpy(&x, b, 4);
          return x;
        }
        default: {
          std::uint64_t x;
          std::memcpy(&x, b, 8);
          return static_cast<double>(x);
        }
      }
  }
}

}  // namespace

ZarrArray ReadZarrArray(const std::string& root, const std::string& dir, std::int64_t max_rows,
                        Sha256& hash) {
  const fs::path base = fs::path(root) / dir;
  const fs::path meta_path = base / ".zarray";
  const std::string where = meta_path.string();
  if (!fs::exists(meta_path)) throw DataError(where + ": missing (no zarr array '" + dir + "')");
  const std::string meta_text = ReadFile(meta_path);
  hash.Update(dir + "/.zarray");
  hash.Update(meta_text);

  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(meta_text);
  } catch (const std::exception& e) {
    throw DataError(where + ": not valid JSON: " + e.what());
  }
  ZarrArray out;
  std::string separator = ".";
  std::string cname;
  try {
    if (meta.at("zarr_format").get<int>() != 2) throw DataError(where + ": zarr_format is not 2");
    out.shape = meta.at("shape").get<std::vector<std::int64_t>>();
    out.chunks = meta.at("chunks").get<std::vector<std::int64_t>>();
    out.dtype = meta.at("dtype").get<std::string>();
    if (meta.at("order").get<std::string>() != "C") {
      throw DataError(where + ": order '" + meta["order"].get<std::string>() +
                      "' is not supported (need C)");
    }
    if (meta.contains("filters") && !meta["filters"].is_null()) {
      throw DataError(where + ": filters are not supported");
    }
    if (meta.contains("dimension_separator")) {
      separator = meta["dimension_separator"].get<std::string>();
    }
    const auto& comp = meta.at("compressor");
    if (!comp.is_null()) {
      const std::string id = comp.at("id").get<std::string>();
      if (id != "blosc") throw DataError(where + ": compressor '" + id + "' is not supported");
      cname = comp.value("cname", std::string());
    }
  } catch (const nlohmann::json::exception& e) {
    throw DataError(where + ": malformed .zarray: " + e.what());
  }
  if (out.shape.empty() || out.shape.size() > 2 || out.chunks.size() != out.shape.size()) {
    throw DataError(where + ": need a 1-D or 2-D array with a chunk shape of the same rank");
  }
  for (std::size_t d = 0; d < out.shape.size(); ++d) {
    if (out.shape[d] < 0 || out.chunks[d] <= 0) throw DataError(where + ": bad shape or chunks");
  }
  const DType dtype = ParseDType(out.dtype, where);
  const bool two_d = out.shape.size() == 2;
  const std::int64_t cols = out.cols();
  const std::int64_t chunk_rows = out.chunks[0];
  const std::int64_t chunk_cols = two_d ? out.chunks[1] : 1;
  out.rows_read = std::min(out.shape[0], std::max<std::int64_t>(0, max_rows));
  out.values.assign(static_cast<std::size_t>(out.rows_read * cols), 0.0);

  const std::size_t chunk_bytes = static_cast<std::size_t>(chunk_rows * chunk_cols * dtype.size);
  std::vector<std::uint8_t> buffer(chunk_bytes);
  const std::int64_t row_chunks = (out.rows_read + chunk_rows - 1) / chunk_rows;
  const std::int64_t col_chunks = (cols + chunk_cols - 1) / chunk_cols;
  for (std::int64_t ci = 0; ci < row_chunks; ++ci) {
    for (std::int64_t cj = 0; cj < col_chunks; ++cj) {
      const std::string key =
          two_d ? std::to_string(ci) + separator + std::to_string(cj) : std::to_string(ci);
      const fs::path chunk_path = base / key;
      const std::string cwhere = chunk_path.string();
      if (!fs::exists(chunk_path)) {
        throw DataError(cwhere +
                        ": chunk missing (pcid does not substitute fill_value for "
                        "absent data chunks)");
      }
      const std::string raw = ReadFile(chunk_path);
      hash.Update(dir + "/" + key);
      hash.Update(raw);
      if (cname.empty() && meta.at("compressor").is_null()) {
        if (raw.size() != chunk_bytes) {
          throw DataError(cwhere + ": uncompressed chunk has " + std::to_string(raw.size()) +
                          " bytes, expected " + std::to_string(chunk_bytes));
        }
        std::memcpy(buffer.data(), raw.data(), chunk_bytes);
      } else {
        std::size_t nbytes = 0;
        if (raw.size() < BLOSC_MIN_HEADER_LENGTH ||
            blosc_cbuffer_validate(raw.data(), raw.size(), &nbytes) != 0) {
          throw DataError(cwhere + ": corrupt or truncated blosc chunk (" +
                          std::to_string(raw.size()) + " bytes)");
        }
        if (nbytes != chunk_bytes) {
          throw DataError(cwhere + ": chunk decodes to " + std::to_string(nbytes) +
                          " bytes, expected " + std::to_string(chunk_bytes) + " for chunk shape");
        }
        const int got = blosc_decompress_ctx(raw.data(), buffer.data(), buffer.size(), 1);
        if (got < 0 || static_cast<std::size_t>(got) != chunk_bytes) {
          throw DataError(cwhere + ": blosc failed to decompress the chunk (corrupt data, code " +
                          std::to_string(got) + ")");
        }
      }
      for (std::int64_t r = 0; r < chunk_rows; ++r) {
        const std::int64_t row = ci * chunk_rows + r;
        if (row >= out.rows_read) break;
        for (std::int64_t c = 0; c < chunk_cols; ++c) {
          const std::int64_t col = cj * chunk_cols + c;
          if (col >= cols) break;
          out.values[static_cast<std::size_t>(row * cols + col)] =
              Decode(buffer.data() + (r * chunk_cols + c) * dtype.size, dtype);
        }
      }
    }
  }
  return out;
}

}  // namespace pcid::eval
