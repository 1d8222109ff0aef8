#include "eval/dataset.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <unordered_map>

#include "eval/sha256.h"
#include "eval/zarr.h"

namespace pcid::eval {
namespace {

namespace fs = std::filesystem;

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

void SplitFields(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      out.push_back(Trim(line.substr(start)));
      return;
    }
    out.push_back(Trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

}  // namespace

void FinishDataset(std::vector<Episode> raw, const LoadOptions& options, const std::string& where,
                   Dataset& out) {
  std::int64_t budget = options.max_frames;
  out.episodes.clear();
  out.frames_read = 0;
  out.episodes_read = 0;
  out.episodes_dropped_short = 0;
  for (Episode& e : raw) {
    if (budget <= 0) break;
    if (e.frames() > budget) {
      e.z.conservativeResize(budget, Eigen::NoChange);
      e.a.conservativeResize(budget, Eigen::NoChange);
    }
    budget -= e.frames();
    out.frames_read += e.frames();
    ++out.episodes_read;
    for (Eigen::Index t = 0; t < e.frames(); ++t) {
      if (!e.z.row(t).allFinite() || !e.a.row(t).allFinite()) {
        throw DataError(where + ": non-finite value (NaN or Inf) in episode " +
                        std::to_string(e.id) + " at frame " + std::to_string(t));
      }
    }
    if (e.frames() < options.min_frames) {
      ++out.episodes_dropped_short;
      continue;
    }
    out.episodes.push_back(std::move(e));
  }
}

Dataset LoadZarrReplay(const std::string& path, const LoadOptions& options) {
  if (!fs::is_directory(path)) throw DataError(path + ": not a directory (expected a .zarr group)");
  Sha256 hash;
  const std::int64_t big = std::numeric_limits<std::int64_t>::max();
  ZarrArray ends = ReadZarrArray(path, options.zarr_episode_ends, big, hash);
  const std::string ends_where = (fs::path(path) / options.zarr_episode_ends).string();
  if (ends.shape.size() != 1) throw DataError(ends_where + ": episode_ends must be 1-D");
  if (ends.dtype[1] != 'i' && ends.dtype[1] != 'u') {
    throw DataError(ends_where + ": episode_ends must have an integer dtype, not " + ends.dtype);
  }
  const std::int64_t total =
      ends.values.empty() ? 0 : static_cast<std::int64_t>(ends.values.back());
  const std::int64_t rows = std::min(total, options.max_frames);
  ZarrArray state = ReadZarrArray(path, options.zarr_state_array, rows, hash);
  ZarrArray action = ReadZarrArray(path, options.zarr_action_array, rows, hash);
  const std::string state_where = (fs::path(path) / options.zarr_state_array).string();
  const std::string action_where = (fs::path(path) / options.zarr_action_array).string();
  if (state.dtype[1] != 'f' || action.dtype[1] != 'f') {
    throw DataError(path + ": state and action arrays must have a float dtype (got " + state.dtype +
                    ", " + action.dtype + ")");
  }
  if (state.shape.size() != 2) throw DataError(state_where + ": state must be 2-D");
  if (action.shape.size() != 2 || action.shape[1] != 2) {
    throw DataError(action_where + ": action must have shape [frames, 2]");
  }
  for (int c : options.zarr_state_columns) {
    if (c < 0 || c >= state.cols()) {
      throw DataError(state_where + ": state column " + std::to_string(c) + " out of range (" +
                      std::to_string(state.cols()) + " columns)");
    }
  }
  if (options.zarr_state_columns.size() != 2) {
    throw DataError(state_where + ": exactly two state columns (pusher x, y) must be selected");
  }
  if (state.shape[0] != total || action.shape[0] != total) {
    throw DataError(path + ": episode_ends ends at " + std::to_string(total) +
                    " frames but state has " + std::to_string(state.shape[0]) + " and action " +
                    std::to_string(action.shape[0]));
  }
  std::vector<Episode> raw;
  std::int64_t begin = 0;
  for (std::size_t e = 0; e < ends.values.size() && begin < rows; ++e) {
    const std::int64_t end = static_cast<std::int64_t>(ends.values[e]);
    if (end <= begin) {
      throw DataError(ends_where + ": episode_ends is not strictly increasing at episode " +
                      std::to_string(e));
    }
    const std::int64_t stop = std::min(end, rows);
    Episode ep;
    ep.id = static_cast<std::int64_t>(e);
    ep.z.resize(stop - begin, 2);
    ep.a.resize(stop - begin, 2);
    for (std::int64_t t = begin; t < stop; ++t) {
      for (int k = 0; k < 2; ++k) {
        ep.z(t - begin, k) = state.values[static_cast<std::size_t>(
            t * state.cols() + options.zarr_state_columns[static_cast<std::size_t>(k)])];
        ep.a(t - begin, k) = action.values[static_cast<std::size_t>(t * 2 + k)];
      }
    }
    raw.push_back(std::move(ep));
    begin = end;
  }
  Dataset out;
  out.source = fs::absolute(path).lexically_normal().string();
  out.sha256 = hash.HexDigest();
  FinishDataset(std::move(raw), options, path, out);
  return out;
}

Dataset LoadCsv(const std::string& path, const LoadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(path + ": cannot open file");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Sha256 hash;
  hash.Update(text);

  std::vector<std::string_view> fields;
  std::size_t pos = 0;
  std::int64_t line_no = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    line = std::string_view(text).substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    return true;
  };
  std::string_view line;
  if (!next_line(line)) throw DataError(path + ": empty file (no header)");
  SplitFields(line, fields);
  std::unordered_map<std::string, int> col;
  for (std::size_t i = 0; i < fields.size(); ++i) col[std::string(fields[i])] = static_cast<int>(i);
  auto find = [&](const std::string& name) {
    auto it = col.find(name);
    if (it == col.end()) throw DataError(path + ": header has no column '" + name + "'");
    return it->second;
  };
  const int ep_col = find(options.csv_episode_column);
  const int frame_col = options.csv_frame_column.empty() ? -1 : find(options.csv_frame_column);
  if (options.csv_state_columns.size() != 2 || options.csv_action_columns.size() != 2) {
    throw DataError(path + ": exactly two state and two action columns must be named");
  }
  const int zc[2] = {find(options.csv_state_columns[0]), find(options.csv_state_columns[1])};
  const int ac[2] = {find(options.csv_action_columns[0]), find(options.csv_action_columns[1])};
  const std::size_t ncols = fields.size();

  auto number = [&](std::string_view f, const char* what) {
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    if (f.empty() || ec != std::errc() || ptr != f.data() + f.size()) {
      throw DataError(path + ":" + std::to_string(line_no) + ": " + what + " field '" +
                      std::string(f) + "' is not a number");
    }
    return v;
  };

  std::vector<Episode> raw;
  std::vector<std::array<double, 4>> rows;
  std::int64_t current = 0, expected_frame = 0, frames = 0;
  bool have = false;
  auto flush = [&]() {
    Episode e;
    e.id = current;
    e.z.resize(static_cast<Eigen::Index>(rows.size()), 2);
    e.a.resize(static_cast<Eigen::Index>(rows.size()), 2);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      e.z.row(static_cast<Eigen::Index>(i)) << rows[i][0], rows[i][1];
      e.a.row(static_cast<Eigen::Index>(i)) << rows[i][2], rows[i][3];
    }
    raw.push_back(std::move(e));
    rows.clear();
  };
  while (frames < options.max_frames && next_line(line)) {
    if (Trim(line).empty()) continue;
    SplitFields(line, fields);
    if (fields.size() != ncols) {
      throw DataError(path + ":" + std::to_string(line_no) + ": row has " +
                      std::to_string(fields.size()) + " columns, header has " +
                      std::to_string(ncols));
    }
    const double epv = number(fields[static_cast<std::size_t>(ep_col)], "episode");
    const auto ep = static_cast<std::int64_t>(epv);
    if (static_cast<double>(ep) != epv) {
      throw DataError(path + ":" + std::to_string(line_no) + ": episode id is not an integer");
    }
    if (!have || ep != current) {
      if (have && ep != current + 1) {
        throw DataError(path + ":" + std::to_string(line_no) +
                        ": episode ids are not contiguous (" + std::to_string(current) +
                        " followed by " + std::to_string(ep) + ")");
      }
      if (have) flush();
      current = ep;
      expected_frame = 0;
      have = true;
    }
    if (frame_col >= 0) {
      const double fv = number(fields[static_cast<std::size_t>(frame_col)], "frame");
      if (fv != static_cast<double>(expected_frame)) {
        throw DataError(path + ":" + std::to_string(line_no) + ": frame index " +
                        std::string(fields[static_cast<std::size_t>(frame_col)]) + " where " +
                        std::to_string(expected_frame) + " was expected in episode " +
                        std::to_string(ep));
      }
    }
    ++expected_frame;
    std::array<double, 4> r{};
    for (int k = 0; k < 2; ++k) {
      r[static_cast<std::size_t>(k)] = number(fields[static_cast<std::size_t>(zc[k])], "state");
      r[static_cast<std::size_t>(2 + k)] =
          number(fields[static_cast<std::size_t>(ac[k])], "action");
    }
    for (double v : r) {
      if (!std::isfinite(v)) {
        throw DataError(path + ":" + std::to_string(line_no) + ": non-finite value (NaN or Inf)");
      }
    }
    rows.push_back(r);
    ++frames;
  }
  if (have) flush();
  if (raw.empty()) throw DataError(path + ": no data rows");
  Dataset out;
  out.source = fs::absolute(path).lexically_normal().string();
  out.sha256 = hash.HexDigest();
  FinishDataset(std::move(raw), options, path, out);
  return out;
}

Dataset LoadDataset(const std::string& path, const LoadOptions& options) {
  if (!fs::exists(path)) throw DataError(path + ": no such file or directory");
  const std::string ext = fs::path(path).extension().string();
  if (fs::is_directory(path)) return LoadZarrReplay(path, options);
  if (ext == ".csv") return LoadCsv(path, options);
  throw DataError(path + ": unrecognised data path (need a .zarr directory or a .csv file)");
}

}  // namespace pcid::eval
