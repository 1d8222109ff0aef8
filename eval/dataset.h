// Demonstration data as pcid uses it: episodes of planar pusher positions z_t and planar position
// goals a_t, one of each per 10 Hz frame, in the dataset's own (pixel) units.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcid::eval {

using Trajectory = Eigen::Matrix<double, Eigen::Dynamic, 2>;

struct Episode {
  std::int64_t id = 0;  // the dataset's own episode index
  Trajectory z;         // frames x 2: pusher position at each frame
  Trajectory a;         // frames x 2: position goal issued at each frame
  std::int64_t frames() const { return z.rows(); }
};

struct Dataset {
  std::vector<Episode> episodes;  // retained episodes, in dataset order
  std::string source;             // what was read: a path, or "simulator:..."
  std::string sha256;             // fingerprint of the bytes read (see README)
  std::int64_t frames_read = 0;   // frames read before dropping short episodes
  std::int64_t episodes_read = 0;
  std::int64_t episodes_dropped_short = 0;  // episodes with fewer than min_frames frames
};

// Thrown for any problem with input data; the message names the file and what is wrong.
class DataError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LoadOptions {
  std::int64_t max_frames = 80000;  // read at most this many frames (the first ones)
  std::int64_t min_frames = 33;     // drop episodes with fewer frames (K + 1)
  // zarr v2 replay buffer layout (diffusion-policy convention).
  std::string zarr_state_array = "data/state";
  std::string zarr_action_array = "data/action";
  std::string zarr_episode_ends = "meta/episode_ends";
  std::vector<int> zarr_state_columns = {0, 1};  // pusher x, y among the state columns
  // LeRobot-style CSV, header-driven.
  std::string csv_episode_column = "episode_index";
  std::string csv_frame_column = "frame_index";  // empty: not checked
  std::vector<std::string> csv_state_columns = {"observation.state.0", "observation.state.1"};
  std::vector<std::string> csv_action_columns = {"action.0", "action.1"};
};

// Loads a `.zarr` directory or a `.csv` file, chosen by the path. Truncates to max_frames, checks
// every value is finite, drops short episodes (counted), and fingerprints what it read.
Dataset LoadDataset(const std::string& path, const LoadOptions& options);
Dataset LoadZarrReplay(const std::string& path, const LoadOptions& options);
Dataset LoadCsv(const std::string& path, const LoadOptions& options);

// Shared by the loaders: applies max_frames to already-split raw episodes, rejects non-finite
// values, drops short episodes. `where` names the input in error messages.
void FinishDataset(std::vector<Episode> raw, const LoadOptions& options, const std::string& where,
                   Dataset& out);

}  // namespace pcid::eval
