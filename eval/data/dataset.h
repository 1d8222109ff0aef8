// Demonstration data as pcid uses it: episodes of states z_t (d_z numbers per frame) and commands
// a_t (d_a numbers per frame), one of each per frame, in the dataset's own units. For PushT a
// state is the pusher's planar position and a command its planar position goal (d_z = d_a = 2,
// pixels, 10 Hz). Which columns of which arrays are states and commands is configuration
// (LoadOptions), for every format; the dimensions are whatever the selection gives.
//
// This layer reads frames and returns episodes. It knows no models, windows or storage.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace pcid::eval {

using Trajectory = Eigen::MatrixXd;  // frames x dimension

struct Episode {
  std::int64_t id = 0;  // the dataset's own episode index
  Trajectory z;         // frames x d_z: the state at each frame
  Trajectory a;         // frames x d_a: the command issued at each frame
  std::int64_t frames() const { return z.rows(); }
};

struct Dataset {
  std::vector<Episode> episodes;  // retained episodes, in dataset order
  std::string source;             // what was read: a path, or "simulator:..."
  std::string sha256;             // fingerprint of the bytes read (docs/running.md, "Data")
  int state_dim = 0;              // d_z
  int command_dim = 0;            // d_a
  std::int64_t frames_read = 0;   // frames read before dropping short episodes
  std::int64_t episodes_read = 0;
  std::int64_t episodes_dropped_short = 0;  // episodes with fewer than min_frames frames
  std::string pictures_not_read;  // features left unread as pictures: "name (video), ..." or ""
};

// Thrown for any problem with input data; the message names the file (and, inside a container,
// the array or group) and what is wrong.
class DataError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LoadOptions {
  std::int64_t max_frames = 80000;  // read at most this many frames (the first ones)
  std::int64_t min_frames = 33;     // drop episodes with fewer frames (K + 1 for the run's K)

  // zarr v2 replay buffer (diffusion-policy layout).
  std::string zarr_state_array = "data/state";
  std::string zarr_action_array = "data/action";
  std::string zarr_episode_ends = "meta/episode_ends";
  std::vector<int> zarr_state_columns = {0, 1};  // PushT: pusher x, y among the 5 state columns
  std::vector<int> zarr_action_columns = {};     // empty: every column of the action array

  // LeRobot-style CSV, header-driven.
  std::string csv_episode_column = "episode_index";
  std::string csv_frame_column = "frame_index";  // empty: not checked
  std::vector<std::string> csv_state_columns = {"observation.state.0", "observation.state.1"};
  std::vector<std::string> csv_action_columns = {"action.0", "action.1"};

  // HDF5 in robomimic's layout: data/demo_<i>/obs/<key> and data/demo_<i>/<action key>, demos in
  // numeric order of <i>. The state is the concatenation of the listed obs keys' columns.
  std::vector<std::string> hdf5_state_keys = {"robot0_eef_pos"};
  std::string hdf5_action_key = "actions";
  std::vector<int> hdf5_action_columns = {};  // empty: every column

  // LeRobot dataset, v2.1 or v3.0 layout (eval/data/lerobot.h). The state is the concatenation of
  // the listed features' columns, of which lerobot_state_columns selects some (empty: all); the
  // command is the action feature's columns, or those lerobot_action_columns selects.
  std::vector<std::string> lerobot_state_features = {"observation.state"};
  std::vector<int> lerobot_state_columns = {};
  std::string lerobot_action_feature = "action";
  std::vector<int> lerobot_action_columns = {};

  // State columns (indices into the selected state) that are angles in radians. Each is unwrapped
  // along its episode: frame t + 1 becomes frame t plus the recorded step taken modulo 2 pi into
  // [-pi, pi), so that forward differences, standardization and the predictors see a continuous
  // angle (PushT's replay stores the block angle wrapped into [0, 2 pi)). Frame 0 keeps its value.
  std::vector<int> angle_columns = {};

  // Repetition, for measuring how a run grows with the data (docs/benchmarks.md): each retained
  // episode is read `repeat` times (RepeatEpisodes). Copy 0 is the episode as read; copy r >= 1
  // is a new episode, id + r (largest id - smallest id + 1), whose every state and command value
  // has independent Gaussian noise of standard deviation repeat_noise added (data units: pixels
  // for PushT; radians on an angle column). max_frames caps the frames of all copies together.
  std::int64_t repeat = 1;
  double repeat_noise = 0.5;

  // True when every option is usable; otherwise false with the reason in *error (naming the
  // key as `data.<name>`).
  bool IsValid(std::string* error) const;
  bool operator==(const LoadOptions&) const = default;
};

// Loads a LeRobot dataset directory (one with meta/info.json or data/chunk-*), a `.zarr`
// directory, a `.csv` file or an `.hdf5` / `.h5` file, chosen by the path.
// Truncates to max_frames, checks every value is finite, drops short episodes (counted), and
// fingerprints what it read.
Dataset LoadDataset(const std::string& path, const LoadOptions& options);

// Episodes given in memory (states and commands already selected, in data units), read as a data
// file's would be: FinishDataset's max_frames, finite values, unwrapped angle columns and short
// episodes dropped. The fingerprint is the SHA-256 of each episode's id, frame count, widths and
// values (little-endian doubles, row by row), so the same arrays always give the same one.
Dataset EpisodesDataset(std::vector<Episode> episodes, const LoadOptions& options,
                        const std::string& source);

// Applies options.repeat to a loaded data set: after the episodes as read come copy 1 of each,
// then copy 2, ..., each drawn from its own stream of `seed` (the run seed), its original id and
// its copy number, so the same seed gives the same data. The frames budget left by max_frames
// ends the copies (the last one may be cut, and is dropped and counted when shorter than
// min_frames); frames_read and episodes_read count the copies. With repeat = 1 nothing changes.
void RepeatEpisodes(Dataset& data, const LoadOptions& options, std::uint64_t seed);

// Shared by the loaders: the requested columns of `available` ones, or all of them when none is
// requested; throws DataError "<where>: <what> column <c> out of range (<n> columns)".
std::vector<int> SelectColumns(const std::vector<int>& requested, std::int64_t available,
                               const std::string& where, const char* what);

// Shared by the loaders: applies max_frames to already-split raw episodes (all with the same
// dimensions), rejects non-finite values, unwraps the angle columns, drops short episodes. `where`
// names the input in errors.
void FinishDataset(std::vector<Episode> raw, const LoadOptions& options, const std::string& where,
                   Dataset& out);

}  // namespace pcid::eval
