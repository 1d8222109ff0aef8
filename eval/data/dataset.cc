#include "eval/data/dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "eval/data/csv.h"
#include "eval/data/hdf5.h"
#include "eval/data/lerobot.h"
#include "eval/data/sha256.h"
#include "eval/data/zarr.h"
#include "stats/random.h"

namespace pcid::eval {
namespace {
namespace fs = std::filesystem;
}  // namespace

bool LoadOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (max_frames < 1) return fail("data.max_frames must be >= 1");
  if (min_frames < 2) return fail("data.min_frames must be >= 2 (one transition)");
  if (repeat < 1) return fail("data.repeat must be >= 1 (1: each episode once)");
  if (!std::isfinite(repeat_noise) || repeat_noise < 0)
    return fail("data.repeat_noise must be a finite number >= 0");
  for (int c : zarr_state_columns) {
    if (c < 0) return fail("data.zarr_state_columns: column indices must be >= 0");
  }
  if (zarr_state_columns.empty()) return fail("data.zarr_state_columns must not be empty");
  for (int c : zarr_action_columns) {
    if (c < 0) return fail("data.zarr_action_columns: column indices must be >= 0");
  }
  if (csv_state_columns.empty()) return fail("data.csv_state_columns must not be empty");
  if (csv_action_columns.empty()) return fail("data.csv_action_columns must not be empty");
  if (hdf5_state_keys.empty()) return fail("data.hdf5_state_keys must not be empty");
  if (hdf5_action_key.empty()) return fail("data.hdf5_action_key must not be empty");
  for (int c : hdf5_action_columns) {
    if (c < 0) return fail("data.hdf5_action_columns: column indices must be >= 0");
  }
  for (int c : angle_columns) {
    if (c < 0) return fail("data.angle_columns: column indices must be >= 0");
  }
  if (lerobot_state_features.empty()) return fail("data.lerobot_state_features must not be empty");
  if (lerobot_action_feature.empty()) return fail("data.lerobot_action_feature must not be empty");
  for (const std::vector<int>* columns : {&lerobot_state_columns, &lerobot_action_columns}) {
    for (int c : *columns) {
      if (c < 0)
        return fail(
            "data.lerobot_state_columns and data.lerobot_action_columns: column "
            "indices must be >= 0");
    }
  }
  return true;
}

std::vector<int> SelectColumns(const std::vector<int>& requested, std::int64_t available,
                               const std::string& where, const char* what) {
  if (requested.empty()) {
    std::vector<int> all(static_cast<std::size_t>(available));
    for (std::size_t c = 0; c < all.size(); ++c) all[c] = static_cast<int>(c);
    return all;
  }
  for (int c : requested) {
    if (c < 0 || c >= available) {
      throw DataError(where + ": " + what + " column " + std::to_string(c) + " out of range (" +
                      std::to_string(available) + " columns)");
    }
  }
  return requested;
}

namespace {

// theta_{t+1} <- theta_t + remainder(theta_{t+1} - theta_t, 2 pi), down the column.
void UnwrapAngles(Eigen::MatrixXd& z, int column) {
  constexpr double kTwoPi = 6.283185307179586476925;
  for (Eigen::Index t = 1; t < z.rows(); ++t) {
    const double recorded = z(t, column);
    const double previous_recorded = z(t - 1, column);  // already unwrapped
    z(t, column) = previous_recorded + std::remainder(recorded - previous_recorded, kTwoPi);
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
  if (!raw.empty()) {
    out.state_dim = static_cast<int>(raw.front().z.cols());
    out.command_dim = static_cast<int>(raw.front().a.cols());
  }
  if (out.state_dim < 1 || out.command_dim < 1) {
    throw DataError(where + ": states and commands need at least one column each");
  }
  for (Episode& e : raw) {
    if (budget <= 0) break;
    if (e.z.cols() != out.state_dim || e.a.cols() != out.command_dim || e.a.rows() != e.z.rows()) {
      throw DataError(where + ": episode " + std::to_string(e.id) +
                      " has states or commands of another shape than the first episode");
    }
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
    for (int c : options.angle_columns) {
      if (c >= out.state_dim) {
        throw DataError(where + ": data.angle_columns names state column " + std::to_string(c) +
                        ", but the state has " + std::to_string(out.state_dim) + " columns");
      }
      UnwrapAngles(e.z, c);
    }
    if (e.frames() < options.min_frames) {
      ++out.episodes_dropped_short;
      continue;
    }
    out.episodes.push_back(std::move(e));
  }
}

void RepeatEpisodes(Dataset& data, const LoadOptions& options, std::uint64_t seed) {
  if (options.repeat <= 1 || data.episodes.empty()) return;
  std::int64_t lo = data.episodes.front().id, hi = lo;
  for (const Episode& e : data.episodes) {
    lo = std::min(lo, e.id);
    hi = std::max(hi, e.id);
  }
  const std::int64_t stride = hi - lo + 1;
  const std::size_t originals = data.episodes.size();
  data.episodes.reserve(originals * static_cast<std::size_t>(options.repeat));
  std::int64_t budget = options.max_frames - data.frames_read;
  for (std::int64_t r = 1; r < options.repeat && budget > 0; ++r) {
    for (std::size_t i = 0; i < originals && budget > 0; ++i) {
      const Episode& e = data.episodes[i];
      const Eigen::Index frames = std::min<std::int64_t>(e.frames(), budget);
      stats::Rng rng(
          stats::DeriveSeed(seed, {stats::Tag("data.repeat"), static_cast<std::uint64_t>(e.id),
                                   static_cast<std::uint64_t>(r)}));
      Episode copy{e.id + r * stride, e.z.topRows(frames), e.a.topRows(frames)};
      for (Eigen::Index t = 0; t < frames; ++t) {
        for (Trajectory* m : {&copy.z, &copy.a}) {
          for (Eigen::Index c = 0; c < m->cols(); ++c)
            (*m)(t, c) += options.repeat_noise * rng.Normal();
        }
      }
      budget -= frames;
      data.frames_read += frames;
      ++data.episodes_read;
      if (frames < options.min_frames) {
        ++data.episodes_dropped_short;
        continue;
      }
      data.episodes.push_back(std::move(copy));
    }
  }
  char noise[32];
  std::snprintf(noise, sizeof noise, "%g", options.repeat_noise);
  data.source +=
      " (each episode " + std::to_string(options.repeat) + " times, noise sd " + noise + ")";
}

Dataset EpisodesDataset(std::vector<Episode> episodes, const LoadOptions& options,
                        const std::string& source) {
  std::string error;
  if (!options.IsValid(&error)) throw DataError(source + ": " + error);
  Sha256 hash;
  for (const Episode& e : episodes) {
    const std::int64_t shape[] = {e.id, e.frames(), e.z.cols(), e.a.cols()};
    hash.Update(shape, sizeof shape);
    for (const Trajectory* m : {&e.z, &e.a}) {
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = *m;
      hash.Update(rows.data(), static_cast<std::size_t>(rows.size()) * sizeof(double));
    }
  }
  Dataset out;
  out.source = source;
  out.sha256 = hash.HexDigest();
  FinishDataset(std::move(episodes), options, source, out);
  return out;
}

Dataset LoadDataset(const std::string& path, const LoadOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw DataError(path + ": " + error);
  if (!fs::exists(path)) throw DataError(path + ": no such file or directory");
  if (fs::is_directory(path)) {
    if (IsLeRobotDataset(path)) return LoadLeRobot(path, options);
    return LoadZarrReplay(path, options);
  }
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".csv") return LoadCsv(path, options);
  if (ext == ".hdf5" || ext == ".h5") return LoadHdf5(path, options);
  throw DataError(path +
                  ": unrecognised data path (need a LeRobot dataset or .zarr directory, a .csv "
                  "file, or an .hdf5 or .h5 file)");
}

}  // namespace pcid::eval
