#include "tests/common/test_util.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace pcid::testing {
namespace fs = std::filesystem;

std::string MakeTempDir(const std::string& stem) {
  std::string tmpl = (fs::temp_directory_path() / (stem + "-XXXXXX")).string();
  if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
  return tmpl;
}

void WriteText(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

std::string RealDataDir() {
  const char* env = std::getenv("PCID_DATA_DIR");
  const std::string dir = env && *env ? env : PCID_TEST_DATA_DIR;
  if (fs::exists(fs::path(dir) / "pusht_cchi_v7_replay.zarr") &&
      fs::exists(fs::path(dir) / "pusht.csv")) {
    return dir;
  }
  return "";
}

std::string SmallRunConfig(const std::string& top_level, const std::string& protocol) {
  return top_level + R"([simulator]
episodes = 30
min_frames = 45
max_frames = 80
[protocol]
)" + protocol +
         R"(calibration_windows = 50
nominal_windows = 60
windows_per_cell = 6
[ensemble]
samples = 512
max_iterations = 6
[history]
samples = 512
max_iterations = 6
[direct]
samples = 256
max_iterations = 20
[variable_horizon]
samples = 256
max_iterations = 20
[channels]
spread_calibration_windows = 50
[rollout]
windows = 30
[intervals]
replicates = 50
)";
}

}  // namespace pcid::testing
