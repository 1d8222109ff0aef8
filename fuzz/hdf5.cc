// Fuzz target for the robomimic HDF5 reader (eval/data/hdf5.h).
//
// Input: the bytes of an HDF5 file. They are written to a temporary file of this process
// (<tmp>/pcid-fuzz-hdf5-<pid>.hdf5, removed at exit) and read with LoadHdf5, with state keys
// robot0_eef_pos and robot0_gripper_qpos, action key "actions", min_frames 2 and max_frames 200.
// An input of odd length selects action columns {2, 0} and max_frames 7 instead, so that both the
// column selection and the frame budget are exercised.
//
// Normal outcomes: a Dataset, or DataError. Anything else (another exception type, a crash, a
// sanitizer report, a hang, an HDF5 file, group or dataset still open after LoadHdf5 returns or
// throws) is a finding.
//
// The HDF5 library is Debian's build, not instrumented: the fuzzer sees no coverage inside it and
// ASan checks only what pcid's code and the intercepted libc calls touch. HDF5 1.10.8 leaks
// memory on some corrupt files (e.g. an object header with a bad checksum: H5Oopen fails and a
// metadata cache entry is never freed, "HDF5: infinite loop closing library" at exit), which pcid
// cannot prevent; LeakSanitizer is told to ignore leaks allocated inside libhdf5, and the count of
// open HDF5 objects is checked instead, so that a handle pcid forgets to close still shows.
#include "eval/data/hdf5.h"

#include <hdf5.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "eval/data/dataset.h"

namespace {

// The process's temporary file, removed when the process exits normally.
struct TempFile {
  std::string path = (std::filesystem::temp_directory_path() /
                      ("pcid-fuzz-hdf5-" + std::to_string(::getpid()) + ".hdf5"))
                         .string();
  ~TempFile() {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
  }
};

// Open files, groups, datasets, attributes and named datatypes, over all files. (HDF5 does not let
// an application count dataspace or transient datatype identifiers.)
ssize_t OpenObjects() { return H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL); }

}  // namespace

// Read by LeakSanitizer (clang's and gcc's) at startup: see the header comment.
extern "C" const char* __lsan_default_suppressions() { return "leak:libhdf5_serial.so\n"; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const TempFile file;
  static const ssize_t open_before = OpenObjects();
  {
    std::ofstream out(file.path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!out) std::abort();  // the harness, not the reader, failed
  }
  pcid::eval::LoadOptions options;
  options.hdf5_state_keys = {"robot0_eef_pos", "robot0_gripper_qpos"};
  options.hdf5_action_key = "actions";
  options.min_frames = 2;
  options.max_frames = 200;  // a corrupt file may claim any frame count; keep inputs fast
  if (size % 2 == 1) {
    options.hdf5_action_columns = {2, 0};
    options.max_frames = 7;
  }
  try {
    const pcid::eval::Dataset d = pcid::eval::LoadHdf5(file.path, options);
    if (d.frames_read > options.max_frames || d.state_dim < 2 || d.command_dim < 1) std::abort();
    for (const pcid::eval::Episode& e : d.episodes) {
      if (e.z.cols() != d.state_dim || e.a.cols() != d.command_dim || e.z.rows() != e.a.rows() ||
          !e.z.allFinite() || !e.a.allFinite()) {
        std::abort();
      }
    }
  } catch (const pcid::eval::DataError&) {
  }
  if (OpenObjects() != open_before) std::abort();  // LoadHdf5 left an HDF5 object open
  return 0;
}
