#include "eval/data/zarr.h"

#include <blosc.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

namespace pcid::eval {
namespace {

namespace fs = std::filesystem;

// The most elements of one chunk, and of the rows read of one array: 2 GiB of doubles.
constexpr std::int64_t kMaxElements = std::int64_t{1} << 28;

std::string ReadFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw DataError(p.string() + ": cannot open file");
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw DataError(p.string() + ": read error");
  return data;
}

// Sets kind, item_size and swap from a numpy dtype string such as "<f4".
void ParseDType(ZarrMetadata& m, const std::string& where) {
  const std::string& s = m.dtype;
  if (s.size() < 3 || (s[0] != '<' && s[0] != '>' && s[0] != '|')) {
    throw DataError(where + ": unsupported dtype '" + s + "'");
  }
  m.kind = s[1];
  const std::string size_text = s.substr(2);
  const bool digits = size_text.size() == 1 && size_text[0] >= '1' && size_text[0] <= '8';
  m.item_size = digits ? size_text[0] - '0' : 0;
  const bool ok = (m.kind == 'f' && (m.item_size == 4 || m.item_size == 8)) ||
                  ((m.kind == 'i' || m.kind == 'u') &&
                   (m.item_size == 1 || m.item_size == 2 || m.item_size == 4 || m.item_size == 8));
  if (!ok) throw DataError(where + ": unsupported dtype '" + s + "' (need f4, f8 or an integer)");
  const bool little = std::endian::native == std::endian::little;
  m.swap = m.item_size > 1 && ((s[0] == '<' && !little) || (s[0] == '>' && little));
}

template <typename T>
double As(const std::uint8_t* b) {
  T x;
  std::memcpy(&x, b, sizeof(T));
  return static_cast<double>(x);
}

double Decode(const std::uint8_t* p, const ZarrMetadata& m) {
  std::uint8_t b[8];
  std::memcpy(b, p, static_cast<std::size_t>(m.item_size));
  if (m.swap) std::reverse(b, b + m.item_size);
  if (m.kind == 'f') return m.item_size == 4 ? As<float>(b) : As<double>(b);
  if (m.kind == 'i') {
    switch (m.item_size) {
      case 1:
        return As<std::int8_t>(b);
      case 2:
        return As<std::int16_t>(b);
      case 4:
        return As<std::int32_t>(b);
      default:
        return As<std::int64_t>(b);
    }
  }
  switch (m.item_size) {
    case 1:
      return As<std::uint8_t>(b);
    case 2:
      return As<std::uint16_t>(b);
    case 4:
      return As<std::uint32_t>(b);
    default:
      return As<std::uint64_t>(b);
  }
}

// A JSON integer. (nlohmann's get<std::int64_t>() also converts a float, which is undefined
// behaviour beyond the integer's range.)
std::int64_t Integer(const nlohmann::json& j, const std::string& where, const char* what) {
  if (!j.is_number_integer() ||
      (j.is_number_unsigned() &&
       j.get<std::uint64_t>() > std::uint64_t{std::numeric_limits<std::int64_t>::max()})) {
    throw DataError(where + ": " + what + ": expected a 64-bit integer");
  }
  return j.get<std::int64_t>();
}

std::vector<std::int64_t> Integers(const nlohmann::json& j, const std::string& where,
                                   const char* what) {
  if (!j.is_array()) throw DataError(where + ": " + what + " must be an array of integers");
  std::vector<std::int64_t> out;
  for (const nlohmann::json& e : j) out.push_back(Integer(e, where, what));
  return out;
}

// The fields of .zarray pcid reads; JSON type errors become DataError.
void ReadMetadataFields(const nlohmann::json& meta, const std::string& where, ZarrMetadata& out) {
  try {
    if (!meta.is_object()) throw DataError(where + ": .zarray is not a JSON object");
    if (Integer(meta.at("zarr_format"), where, "zarr_format") != 2) {
      throw DataError(where + ": zarr_format is not 2");
    }
    out.shape = Integers(meta.at("shape"), where, "shape");
    out.chunks = Integers(meta.at("chunks"), where, "chunks");
    out.dtype = meta.at("dtype").get<std::string>();
    const std::string order = meta.at("order").get<std::string>();
    if (order != "C") throw DataError(where + ": order '" + order + "' is not supported (need C)");
    if (meta.contains("filters") && !meta["filters"].is_null()) {
      throw DataError(where + ": filters are not supported");
    }
    if (meta.contains("dimension_separator")) {
      out.separator = meta["dimension_separator"].get<std::string>();
      if (out.separator != "." && out.separator != "/") {
        throw DataError(where + ": dimension_separator must be '.' or '/'");
      }
    }
    const auto& comp = meta.at("compressor");
    if (!comp.is_null()) {
      const std::string id = comp.at("id").get<std::string>();
      if (id != "blosc") throw DataError(where + ": compressor '" + id + "' is not supported");
      out.blosc = true;
    }
  } catch (const nlohmann::json::exception& e) {
    throw DataError(where + ": malformed .zarray: " + e.what());
  }
}

// Copies the rows of chunk (ci, cj) that lie within the rows read into the row-major values.
void CopyChunk(const std::vector<std::uint8_t>& chunk, std::int64_t ci, std::int64_t cj,
               ZarrArray& out) {
  const ZarrMetadata& m = out.meta;
  const std::int64_t chunk_rows = m.chunks[0], chunk_cols = m.chunk_cols(), cols = m.cols();
  for (std::int64_t r = 0; r < chunk_rows; ++r) {
    const std::int64_t row = ci * chunk_rows + r;
    if (row >= out.rows_read) break;
    for (std::int64_t c = 0; c < chunk_cols; ++c) {
      const std::int64_t col = cj * chunk_cols + c;
      if (col >= cols) break;
      out.values[static_cast<std::size_t>(row * cols + col)] =
          Decode(chunk.data() + (r * chunk_cols + c) * m.item_size, m);
    }
  }
}

// The selected columns of a row-major array as a frames x columns matrix slice [begin, end).
Trajectory Columns(const ZarrArray& arr, const std::vector<int>& columns, std::int64_t begin,
                   std::int64_t end) {
  Trajectory out(end - begin, static_cast<Eigen::Index>(columns.size()));
  for (std::int64_t t = begin; t < end; ++t) {
    for (std::size_t k = 0; k < columns.size(); ++k) {
      out(t - begin, static_cast<Eigen::Index>(k)) =
          arr.values[static_cast<std::size_t>(t * arr.cols() + columns[k])];
    }
  }
  return out;
}

}  // namespace

std::size_t ZarrMetadata::chunk_bytes() const {
  return static_cast<std::size_t>(chunks[0] * chunk_cols() * item_size);
}

ZarrMetadata ParseZarrMetadata(std::string_view text, const std::string& where) {
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw DataError(where + ": not valid JSON: " + e.what());
  }
  ZarrMetadata out;
  ReadMetadataFields(meta, where, out);
  if (out.shape.empty() || out.shape.size() > 2 || out.chunks.size() != out.shape.size()) {
    throw DataError(where + ": need a 1-D or 2-D array with a chunk shape of the same rank");
  }
  for (std::size_t d = 0; d < out.shape.size(); ++d) {
    if (out.shape[d] < 0 || out.chunks[d] <= 0 || out.chunks[d] > kMaxElements) {
      throw DataError(where + ": bad shape or chunks");
    }
  }
  if (out.chunks[0] * out.chunk_cols() > kMaxElements) {
    throw DataError(where + ": chunk too large");
  }
  if (out.cols() > kMaxElements) throw DataError(where + ": too many columns");
  ParseDType(out, where);
  return out;
}

void DecodeZarrChunk(std::string_view stored, const ZarrMetadata& meta, const std::string& where,
                     std::vector<std::uint8_t>& out) {
  const std::size_t expected = meta.chunk_bytes();
  if (!meta.blosc) {
    if (stored.size() != expected) {
      throw DataError(where + ": uncompressed chunk has " + std::to_string(stored.size()) +
                      " bytes, expected " + std::to_string(expected));
    }
    out.assign(stored.begin(), stored.end());
    return;
  }
  std::size_t nbytes = 0;
  if (stored.size() < BLOSC_MIN_HEADER_LENGTH ||
      blosc_cbuffer_validate(stored.data(), stored.size(), &nbytes) != 0) {
    throw DataError(where + ": corrupt or truncated blosc chunk (" + std::to_string(stored.size()) +
                    " bytes)");
  }
  if (nbytes != expected) {
    throw DataError(where + ": chunk decodes to " + std::to_string(nbytes) + " bytes, expected " +
                    std::to_string(expected) + " for chunk shape");
  }
  out.resize(expected);
  const int got = blosc_decompress_ctx(stored.data(), out.data(), out.size(), 1);
  if (got < 0 || static_cast<std::size_t>(got) != expected) {
    throw DataError(where + ": blosc failed to decompress the chunk (corrupt data, code " +
                    std::to_string(got) + ")");
  }
}

ZarrArray ReadZarrArray(const std::string& root, const std::string& dir, std::int64_t max_rows,
                        Sha256& hash) {
  const fs::path base = fs::path(root) / dir;
  const fs::path meta_path = base / ".zarray";
  const std::string where = meta_path.string();
  if (!fs::exists(meta_path)) throw DataError(where + ": missing (no zarr array '" + dir + "')");
  const std::string meta_text = ReadFile(meta_path);
  hash.Update(dir + "/.zarray");
  hash.Update(meta_text);

  ZarrArray out;
  out.meta = ParseZarrMetadata(meta_text, where);
  const ZarrMetadata& m = out.meta;
  out.rows_read = std::min(m.shape[0], std::max<std::int64_t>(0, max_rows));
  if (m.cols() > 0 && out.rows_read > kMaxElements / m.cols()) {
    throw DataError(where + ": " + std::to_string(out.rows_read) + " rows of " +
                    std::to_string(m.cols()) + " columns are too many values (at most 2^28)");
  }
  out.values.assign(static_cast<std::size_t>(out.rows_read * m.cols()), 0.0);
  std::vector<std::uint8_t> chunk;
  const std::int64_t row_chunks = (out.rows_read + m.chunks[0] - 1) / m.chunks[0];
  const std::int64_t col_chunks = (m.cols() + m.chunk_cols() - 1) / m.chunk_cols();
  for (std::int64_t ci = 0; ci < row_chunks; ++ci) {
    for (std::int64_t cj = 0; cj < col_chunks; ++cj) {
      const std::string key = m.shape.size() == 2
                                  ? std::to_string(ci) + m.separator + std::to_string(cj)
                                  : std::to_string(ci);
      const fs::path chunk_path = base / key;
      if (!fs::exists(chunk_path)) {
        throw DataError(chunk_path.string() +
                        ": chunk missing (pcid does not substitute fill_value for absent data "
                        "chunks)");
      }
      const std::string stored = ReadFile(chunk_path);
      hash.Update(dir + "/" + key);
      hash.Update(stored);
      DecodeZarrChunk(stored, m, chunk_path.string(), chunk);
      CopyChunk(chunk, ci, cj, out);
    }
  }
  return out;
}

Dataset LoadZarrReplay(const std::string& path, const LoadOptions& options) {
  if (!fs::is_directory(path)) throw DataError(path + ": not a directory (expected a .zarr group)");
  Sha256 hash;
  const ZarrArray ends = ReadZarrArray(path, options.zarr_episode_ends,
                                       std::numeric_limits<std::int64_t>::max(), hash);
  const std::string ends_where = (fs::path(path) / options.zarr_episode_ends).string();
  if (ends.meta.shape.size() != 1) throw DataError(ends_where + ": episode_ends must be 1-D");
  if (ends.meta.kind != 'i' && ends.meta.kind != 'u') {
    throw DataError(ends_where + ": episode_ends must have an integer dtype, not " +
                    ends.meta.dtype);
  }
  const std::int64_t total =
      ends.values.empty() ? 0 : static_cast<std::int64_t>(ends.values.back());
  const std::int64_t rows = std::min(total, options.max_frames);
  const ZarrArray state = ReadZarrArray(path, options.zarr_state_array, rows, hash);
  const ZarrArray action = ReadZarrArray(path, options.zarr_action_array, rows, hash);
  const std::string state_where = (fs::path(path) / options.zarr_state_array).string();
  const std::string action_where = (fs::path(path) / options.zarr_action_array).string();
  if (state.meta.kind != 'f' || action.meta.kind != 'f') {
    throw DataError(path + ": state and action arrays must have a float dtype (got " +
                    state.meta.dtype + ", " + action.meta.dtype + ")");
  }
  if (state.meta.shape.size() != 2) throw DataError(state_where + ": state must be 2-D");
  if (action.meta.shape.size() != 2) throw DataError(action_where + ": action must be 2-D");
  const std::vector<int> zc =
      SelectColumns(options.zarr_state_columns, state.cols(), state_where, "state");
  const std::vector<int> ac =
      SelectColumns(options.zarr_action_columns, action.cols(), action_where, "action");
  if (state.meta.shape[0] != total || action.meta.shape[0] != total) {
    throw DataError(path + ": episode_ends ends at " + std::to_string(total) +
                    " frames but state has " + std::to_string(state.meta.shape[0]) +
                    " and action " + std::to_string(action.meta.shape[0]));
  }
  std::vector<Episode> raw;
  std::int64_t begin = 0;
  for (std::size_t e = 0; e < ends.values.size() && begin < rows; ++e) {
    const auto end = static_cast<std::int64_t>(ends.values[e]);
    if (end <= begin) {
      throw DataError(ends_where + ": episode_ends is not strictly increasing at episode " +
                      std::to_string(e));
    }
    const std::int64_t stop = std::min(end, rows);
    raw.push_back({static_cast<std::int64_t>(e), Columns(state, zc, begin, stop),
                   Columns(action, ac, begin, stop)});
    begin = end;
  }
  Dataset out;
  out.source = fs::absolute(path).lexically_normal().string();
  out.sha256 = hash.HexDigest();
  out.state_dim = static_cast<int>(zc.size());
  out.command_dim = static_cast<int>(ac.size());
  FinishDataset(std::move(raw), options, path, out);
  return out;
}

}  // namespace pcid::eval
