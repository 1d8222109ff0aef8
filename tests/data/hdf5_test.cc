// The HDF5 reader (eval/data/hdf5.h) on small robomimic-layout files written here with the HDF5 C
// API.
#include "eval/data/hdf5.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "eval/data/dataset.h"
#include "eval/data/sha256.h"
#include "tests/common/test_util.h"
#include "tests/common/zarr_writer.h"

namespace pcid::eval {
namespace {
namespace fs = std::filesystem;
using testing::MakeTempDir;
using testing::WriteText;
using testing::WriteZarrArray;

// Writes an HDF5 file; datasets are created with their intermediate groups.
class H5Writer {
 public:
  explicit H5Writer(const std::string& path)
      : file_(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)) {
    if (file_ < 0) throw std::runtime_error("H5Fcreate failed: " + path);
  }
  H5Writer(const H5Writer&) = delete;
  H5Writer& operator=(const H5Writer&) = delete;
  ~H5Writer() { H5Fclose(file_); }

  // A dataset of `dims` (empty: scalar) stored as `type`; `values` (row-major doubles, converted
  // by HDF5) are written unless empty. `chunks` makes it chunked (unwritten chunks cost nothing).
  void Write(const std::string& name, const std::vector<double>& values,
             const std::vector<hsize_t>& dims, hid_t type,
             const std::vector<hsize_t>& chunks = {}) {
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (!chunks.empty()) H5Pset_chunk(dcpl, static_cast<int>(chunks.size()), chunks.data());
    const hid_t space = dims.empty()
                            ? H5Screate(H5S_SCALAR)
                            : H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t ds = H5Dcreate2(file_, name.c_str(), type, space, lcpl, dcpl, H5P_DEFAULT);
    const bool ok = ds >= 0 && (values.empty() || H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL,
                                                           H5P_DEFAULT, values.data()) >= 0);
    if (ds >= 0) H5Dclose(ds);
    H5Sclose(space);
    H5Pclose(dcpl);
    H5Pclose(lcpl);
    if (!ok) throw std::runtime_error("cannot write dataset " + name);
  }
  void Group(const std::string& name) {
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    const hid_t g = H5Gcreate2(file_, name.c_str(), lcpl, H5P_DEFAULT, H5P_DEFAULT);
    H5Pclose(lcpl);
    if (g < 0) throw std::runtime_error("cannot create group " + name);
    H5Gclose(g);
  }
  // An integer attribute on an existing object (robomimic puts `total` and `env_args` on data).
  void Attribute(const std::string& object, const std::string& name, long long value) {
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t attr = H5Acreate_by_name(file_, object.c_str(), name.c_str(), H5T_STD_I64LE, space,
                                         H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const bool ok = attr >= 0 && H5Awrite(attr, H5T_NATIVE_LLONG, &value) >= 0;
    if (attr >= 0) H5Aclose(attr);
    H5Sclose(space);
    if (!ok) throw std::runtime_error("cannot write attribute " + name);
  }
  void Delete(const std::string& name) {
    if (H5Ldelete(file_, name.c_str(), H5P_DEFAULT) < 0) {
      throw std::runtime_error("cannot delete " + name);
    }
  }

 private:
  hid_t file_;
};

// frames x cols values, row-major: offset + t + c / 8 (exact in float32), distinct per column.
std::vector<double> Values(int frames, int cols, double offset) {
  std::vector<double> v;
  for (int t = 0; t < frames; ++t) {
    for (int c = 0; c < cols; ++c) v.push_back(offset + t + c / 8.0);
  }
  return v;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const DataError& e) {
    return e.what();
  }
  return "(no DataError)";
}

std::string FileSha256(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Sha256 hash;
  hash.Update(bytes);
  return hash.HexDigest();
}

// One robomimic demo: obs/eef (frames x 3, float32), obs/grip (1-D, float64), actions (frames x 7,
// float64), plus members pcid does not read.
void WriteDemo(H5Writer& w, int i, int frames) {
  const std::string g = "data/demo_" + std::to_string(i);
  const double base = 1000.0 * i;
  const auto n = static_cast<hsize_t>(frames);
  w.Write(g + "/obs/eef", Values(frames, 3, base), {n, 3}, H5T_IEEE_F32LE);
  w.Write(g + "/obs/grip", Values(frames, 1, base + 500), {n}, H5T_IEEE_F64LE);
  w.Write(g + "/actions", Values(frames, 7, base + 100), {n, 7}, H5T_IEEE_F64LE);
  w.Write(g + "/rewards", Values(frames, 1, 0), {n}, H5T_IEEE_F64LE);
  w.Write(g + "/next_obs/eef", Values(frames, 3, 0), {n, 3}, H5T_STD_I32LE);  // never read
}

LoadOptions RobomimicOptions() {
  LoadOptions o;
  o.hdf5_state_keys = {"eef", "grip"};
  return o;
}

TEST(Hdf5, ReadsDemosInNumericOrderConcatenatingObsKeys) {
  const std::string path = MakeTempDir("pcid-hdf5") + "/demos.hdf5";
  {
    H5Writer w(path);
    WriteDemo(w, 10, 50);  // written first; HDF5 lists names as demo_0, demo_10, demo_2
    WriteDemo(w, 0, 40);
    WriteDemo(w, 2, 35);
    w.Attribute("data", "total", 125);
  }
  LoadOptions o = RobomimicOptions();
  o.hdf5_action_columns = {6, 0};
  const Dataset d = LoadDataset(path, o);
  ASSERT_EQ(d.episodes.size(), 3u);
  EXPECT_EQ(d.state_dim, 4);
  EXPECT_EQ(d.command_dim, 2);
  EXPECT_EQ(d.frames_read, 125);
  EXPECT_EQ(d.episodes_read, 3);
  const int ids[] = {0, 2, 10}, frames[] = {40, 35, 50};
  for (int e = 0; e < 3; ++e) {
    const Episode& ep = d.episodes[static_cast<std::size_t>(e)];
    ASSERT_EQ(ep.id, ids[e]);
    ASSERT_EQ(ep.frames(), frames[e]);
    ASSERT_EQ(ep.a.rows(), frames[e]);
    const double base = 1000.0 * ids[e];
    for (Eigen::Index t = 0; t < ep.frames(); ++t) {
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(ep.z(t, c), base + static_cast<double>(t) + c / 8.0) << ids[e] << " " << t;
      }
      ASSERT_EQ(ep.z(t, 3), base + 500 + static_cast<double>(t));
      ASSERT_EQ(ep.a(t, 0), base + 100 + static_cast<double>(t) + 6 / 8.0);
      ASSERT_EQ(ep.a(t, 1), base + 100 + static_cast<double>(t));
    }
  }
  EXPECT_EQ(d.source, fs::absolute(path).lexically_normal().string());
  EXPECT_EQ(d.sha256, FileSha256(path));

  o.hdf5_action_columns = {};  // every column
  o.hdf5_state_keys = {"grip"};
  const Dataset all = LoadDataset(path, o);
  EXPECT_EQ(all.state_dim, 1);
  EXPECT_EQ(all.command_dim, 7);
  EXPECT_EQ(all.episodes[2].a(49, 5), 10000 + 100 + 49 + 5 / 8.0);
}

TEST(Hdf5, ReadsH5ExtensionAndAnotherActionKey) {
  const std::string path = MakeTempDir("pcid-hdf5") + "/abs.h5";
  {
    H5Writer w(path);
    WriteDemo(w, 0, 40);
    w.Write("data/demo_0/actions_abs", Values(40, 2, 7), {40, 2}, H5T_IEEE_F32LE);
  }
  LoadOptions o = RobomimicOptions();
  o.hdf5_action_key = "actions_abs";
  const Dataset d = LoadDataset(path, o);
  ASSERT_EQ(d.episodes.size(), 1u);
  EXPECT_EQ(d.command_dim, 2);
  EXPECT_EQ(d.episodes[0].a(39, 1), 7 + 39 + 1 / 8.0);
}

TEST(Hdf5, MaxFramesCutsAndShortEpisodesAreDropped) {
  const std::string path = MakeTempDir("pcid-hdf5") + "/cut.hdf5";
  {
    H5Writer w(path);
    WriteDemo(w, 0, 40);
    WriteDemo(w, 1, 10);
    WriteDemo(w, 2, 35);
  }
  LoadOptions o = RobomimicOptions();
  const Dataset d = LoadDataset(path, o);
  ASSERT_EQ(d.episodes.size(), 2u);  // the 10-frame demo is dropped
  EXPECT_EQ(d.episodes_dropped_short, 1);
  EXPECT_EQ(d.frames_read, 85);
  EXPECT_EQ(d.episodes[1].id, 2);

  o.max_frames = 60;  // 40 + 10 + the first 10 frames of demo_2 (then dropped)
  const Dataset t = LoadDataset(path, o);
  EXPECT_EQ(t.frames_read, 60);
  EXPECT_EQ(t.episodes_read, 3);
  ASSERT_EQ(t.episodes.size(), 1u);
  EXPECT_EQ(t.episodes_dropped_short, 2);

  o.max_frames = 75;  // demo_2 cut to 25 frames, its last one frame 24
  o.min_frames = 20;
  const Dataset u = LoadDataset(path, o);
  ASSERT_EQ(u.episodes.size(), 2u);
  EXPECT_EQ(u.episodes[1].frames(), 25);
  EXPECT_EQ(u.episodes[1].z(24, 3), 2000 + 500 + 24);
}

TEST(Hdf5, DemosAfterTheFrameBudgetAreNotRead) {
  const std::string path = MakeTempDir("pcid-hdf5") + "/budget.hdf5";
  {
    H5Writer w(path);
    WriteDemo(w, 0, 40);
    WriteDemo(w, 1, 40);
    w.Delete("data/demo_1/actions");
  }
  LoadOptions o = RobomimicOptions();
  o.max_frames = 40;
  EXPECT_EQ(LoadDataset(path, o).frames_read, 40);
  o.max_frames = 41;
  EXPECT_EQ(ErrorOf([&] { LoadDataset(path, o); }), path + ": data/demo_1: no dataset 'actions'");
}

TEST(Hdf5, HugeClaimedFrameCountsAreNotAllocated) {
  // 2^40 frames in unwritten chunks: a few kilobytes on disk; reading it all would need 24 TiB.
  const std::string dir = MakeTempDir("pcid-hdf5");
  const std::string path = dir + "/huge.hdf5";
  const hsize_t huge = hsize_t{1} << 40;
  {
    H5Writer w(path);
    w.Write("data/demo_0/obs/eef", {}, {huge, 3}, H5T_IEEE_F32LE, {1024, 3});
    w.Write("data/demo_0/actions", {}, {huge, 2}, H5T_IEEE_F32LE, {1024, 2});
  }
  LoadOptions o;
  o.hdf5_state_keys = {"eef"};
  o.max_frames = 100;
  const Dataset d = LoadDataset(path, o);
  EXPECT_EQ(d.frames_read, 100);
  ASSERT_EQ(d.episodes.size(), 1u);
  EXPECT_EQ(d.episodes[0].z(99, 2), 0.0);  // the fill value

  const std::string wide = dir + "/wide.hdf5";
  {
    H5Writer w(wide);
    w.Write("data/demo_0/obs/eef", {}, {40, huge}, H5T_IEEE_F32LE, {1, 1024});
    w.Write("data/demo_0/actions", Values(40, 2, 0), {40, 2}, H5T_IEEE_F32LE);
  }
  EXPECT_EQ(ErrorOf([&] { LoadDataset(wide, o); }),
            wide + ": data/demo_0/obs/eef: 1099511627776 columns (need 1 to 64)");
}

TEST(Hdf5, SameFramesAsAZarrReplayGiveIdenticalEpisodes) {
  const std::string dir = MakeTempDir("pcid-hdf5-zarr");
  const int frames[] = {40, 12, 37};
  std::vector<double> state, action, ends;
  {
    H5Writer w(dir + "/same.hdf5");
    for (int e = 0; e < 3; ++e) {
      // Values not exact in float32: both stores round them the same way.
      std::vector<double> s = Values(frames[e], 3, 0.1 * e), a = Values(frames[e], 2, 0.3 + e);
      for (double& v : s) v *= 1.1;
      const auto n = static_cast<hsize_t>(frames[e]);
      w.Write("data/demo_" + std::to_string(e) + "/obs/eef", s, {n, 3}, H5T_IEEE_F32LE);
      w.Write("data/demo_" + std::to_string(e) + "/actions", a, {n, 2}, H5T_IEEE_F32LE);
      state.insert(state.end(), s.begin(), s.end());
      action.insert(action.end(), a.begin(), a.end());
      ends.push_back(static_cast<double>(state.size() / 3));
    }
  }
  const std::string zarr = dir + "/same.zarr";
  const auto total = static_cast<std::int64_t>(state.size() / 3);
  WriteText(zarr + "/.zgroup", "{\"zarr_format\": 2}");
  WriteZarrArray(zarr, "data/state", state, {total, 3}, {7, 3}, "<f4");
  WriteZarrArray(zarr, "data/action", action, {total, 2}, {7, 2}, "<f4");
  WriteZarrArray(zarr, "meta/episode_ends", ends, {3}, {4}, "<i8");

  LoadOptions o;
  o.hdf5_state_keys = {"eef"};
  o.zarr_state_columns = {0, 1, 2};
  const Dataset h = LoadDataset(dir + "/same.hdf5", o);
  const Dataset z = LoadDataset(zarr, o);
  ASSERT_EQ(h.episodes.size(), 2u);
  ASSERT_EQ(z.episodes.size(), h.episodes.size());
  EXPECT_EQ(h.frames_read, z.frames_read);
  EXPECT_EQ(h.episodes_dropped_short, z.episodes_dropped_short);
  EXPECT_EQ(h.state_dim, z.state_dim);
  EXPECT_EQ(h.command_dim, z.command_dim);
  for (std::size_t e = 0; e < h.episodes.size(); ++e) {
    EXPECT_EQ(h.episodes[e].id, z.episodes[e].id);
    EXPECT_EQ(h.episodes[e].z, z.episodes[e].z) << "episode " << e;
    EXPECT_EQ(h.episodes[e].a, z.episodes[e].a) << "episode " << e;
  }
  EXPECT_NE(h.episodes[1].z(3, 1), (0.1 * 2 + 3 + 1 / 8.0) * 1.1);  // rounded through float32
}

// Each case writes a good two-demo file, breaks it with `edit`, and expects exactly
// "<file>: <message>" from the loader.
class Hdf5Errors : public ::testing::Test {
 protected:
  std::string Load(const std::string& name, const std::function<void(H5Writer&)>& edit,
                   const LoadOptions& o = RobomimicOptions()) {
    const std::string path = dir_ + "/" + name + ".hdf5";
    {
      H5Writer w(path);
      WriteDemo(w, 0, 40);
      WriteDemo(w, 1, 40);
      w.Attribute("data", "total", 80);
      edit(w);
    }
    const std::string msg = ErrorOf([&] { LoadDataset(path, o); });
    EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0) << name << ": a handle leaked";
    return msg;
  }
  std::string File(const std::string& name) const { return dir_ + "/" + name + ".hdf5"; }
  const std::string dir_ = MakeTempDir("pcid-hdf5-bad");
};

TEST_F(Hdf5Errors, FileAndDataGroup) {
  const std::string text = dir_ + "/text.hdf5";
  WriteText(text, "episode_index,x\n0,1\n");
  EXPECT_EQ(ErrorOf([&] { LoadDataset(text, RobomimicOptions()); }), text + ": not an HDF5 file");

  const std::string nodata = dir_ + "/nodata.hdf5";
  { H5Writer(nodata).Group("mask"); }
  EXPECT_EQ(ErrorOf([&] { LoadDataset(nodata, RobomimicOptions()); }),
            nodata + ": no group 'data'");

  const std::string flat = dir_ + "/flat.hdf5";
  { H5Writer(flat).Write("data", Values(4, 1, 0), {4}, H5T_IEEE_F64LE); }
  EXPECT_EQ(ErrorOf([&] { LoadDataset(flat, RobomimicOptions()); }),
            flat + ": data: group expected, found a dataset");

  const std::string empty = dir_ + "/empty.hdf5";
  {
    H5Writer w(empty);
    w.Group("data");
    w.Attribute("data", "total", 0);
  }
  EXPECT_EQ(ErrorOf([&] { LoadDataset(empty, RobomimicOptions()); }),
            empty + ": data: no demo_<i> groups");
}

TEST(Hdf5, SilencesHdf5ErrorPrintingAndRestoresIt) {
  H5E_auto2_t func = nullptr;
  void* data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &func, &data);
  ASSERT_NE(func, nullptr);  // HDF5's default: print the error stack
  // A file cut short: its superblock is intact but the data it points at is gone, so H5Fopen
  // fails (and would print HDF5's error stack).
  const std::string path = MakeTempDir("pcid-hdf5") + "/cut.hdf5";
  {
    H5Writer w(path);
    WriteDemo(w, 0, 40);
  }
  fs::resize_file(path, fs::file_size(path) / 2);
  ::testing::internal::CaptureStderr();
  const std::string msg = ErrorOf([&] { LoadDataset(path, RobomimicOptions()); });
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(msg.rfind(path + ": cannot open as HDF5 (HDF5: truncated file", 0), 0u) << msg;
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
  H5E_auto2_t after = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &after, &data);
  EXPECT_EQ(after, func);
}

TEST_F(Hdf5Errors, MembersOfDataThatAreNotDemoGroups) {
  const std::string not_demo =
      ": not a demo_<i> group (i a non-negative integer, no leading zeros)";
  EXPECT_EQ(Load("mask", [](H5Writer& w) { w.Group("data/mask"); }),
            File("mask") + ": data/mask" + not_demo);
  EXPECT_EQ(Load("zero", [](H5Writer& w) { w.Group("data/demo_02"); }),
            File("zero") + ": data/demo_02" + not_demo);
  EXPECT_EQ(Load("sign", [](H5Writer& w) { w.Group("data/demo_-3"); }),
            File("sign") + ": data/demo_-3" + not_demo);
  EXPECT_EQ(Load("bare", [](H5Writer& w) { w.Group("data/demo_"); }),
            File("bare") + ": data/demo_" + not_demo);
  // Every member is checked, also those past the frame budget (here only demo_0 is read).
  LoadOptions o = RobomimicOptions();
  o.max_frames = 40;
  EXPECT_EQ(
      Load(
          "dataset", [](H5Writer& w) { w.Write("data/demo_5", {1}, {1}, H5T_IEEE_F64LE); }, o),
      File("dataset") + ": data/demo_5: group expected, found a dataset");
}

TEST_F(Hdf5Errors, MissingGroupsAndDatasets) {
  EXPECT_EQ(Load("noobs", [](H5Writer& w) { w.Delete("data/demo_1/obs"); }),
            File("noobs") + ": data/demo_1: no group 'obs'");
  EXPECT_EQ(Load("nokey", [](H5Writer& w) { w.Delete("data/demo_1/obs/grip"); }),
            File("nokey") + ": data/demo_1/obs: no dataset 'grip'");
  EXPECT_EQ(Load("noact", [](H5Writer& w) { w.Delete("data/demo_1/actions"); }),
            File("noact") + ": data/demo_1: no dataset 'actions'");
  LoadOptions o = RobomimicOptions();
  o.hdf5_action_key = "actions_abs";
  EXPECT_EQ(Load(
                "nokeyopt", [](H5Writer&) {}, o),
            File("nokeyopt") + ": data/demo_0: no dataset 'actions_abs'");
  EXPECT_EQ(Load("keygroup",
                 [](H5Writer& w) {
                   w.Delete("data/demo_1/obs/eef");
                   w.Group("data/demo_1/obs/eef");
                 }),
            File("keygroup") + ": data/demo_1/obs/eef: dataset expected, found a group");
}

TEST_F(Hdf5Errors, RanksColumnsAndTypes) {
  auto replace_eef = [](std::vector<hsize_t> dims, hid_t type) {
    return [dims, type](H5Writer& w) {
      w.Delete("data/demo_1/obs/eef");
      hsize_t n = 1;
      for (hsize_t d : dims) n *= d;
      w.Write("data/demo_1/obs/eef", Values(static_cast<int>(n), 1, 0), dims, type);
    };
  };
  const std::string eef = ": data/demo_1/obs/eef: ";
  EXPECT_EQ(Load("rank3", replace_eef({40, 3, 1}, H5T_IEEE_F32LE)),
            File("rank3") + eef + "2-D float dataset expected, found a 3-D one");
  EXPECT_EQ(Load("scalar", replace_eef({}, H5T_IEEE_F32LE)),
            File("scalar") + eef + "2-D float dataset expected, found a 0-D one");
  EXPECT_EQ(Load("cols0", replace_eef({40, 0}, H5T_IEEE_F32LE)),
            File("cols0") + eef + "0 columns (need 1 to 64)");
  EXPECT_EQ(Load("cols65", replace_eef({40, 65}, H5T_IEEE_F32LE)),
            File("cols65") + eef + "65 columns (need 1 to 64)");
  EXPECT_EQ(Load("int", replace_eef({40, 3}, H5T_STD_I64LE)),
            File("int") + eef + "float32 or float64 values expected, found 64-bit integer ones");
  EXPECT_EQ(Load("uint8", replace_eef({40, 3}, H5T_STD_U8LE)),
            File("uint8") + eef + "float32 or float64 values expected, found 8-bit integer ones");
  const std::string str = Load("string", [](H5Writer& w) {
    w.Delete("data/demo_1/obs/eef");
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, 8);
    w.Write("data/demo_1/obs/eef", {}, {40, 3}, type);
    H5Tclose(type);
  });
  EXPECT_EQ(str, File("string") + eef + "float32 or float64 values expected, found string ones");
  // Big-endian float64 is a float64: accepted and converted.
  EXPECT_EQ(Load("be", replace_eef({40, 3}, H5T_IEEE_F64BE)), "(no DataError)");
}

TEST_F(Hdf5Errors, FramesColumnsAndValues) {
  EXPECT_EQ(Load("frames",
                 [](H5Writer& w) {
                   w.Delete("data/demo_1/actions");
                   w.Write("data/demo_1/actions", Values(41, 7, 0), {41, 7}, H5T_IEEE_F64LE);
                 }),
            File("frames") + ": data/demo_1: obs/eef has 40 frames, actions has 41");
  EXPECT_EQ(Load("gripframes",
                 [](H5Writer& w) {
                   w.Delete("data/demo_0/obs/grip");
                   w.Write("data/demo_0/obs/grip", Values(39, 1, 0), {39}, H5T_IEEE_F64LE);
                 }),
            File("gripframes") + ": data/demo_0: obs/grip has 39 frames, actions has 40");
  EXPECT_EQ(Load("width",
                 [](H5Writer& w) {
                   w.Delete("data/demo_1/obs/eef");
                   w.Write("data/demo_1/obs/eef", Values(40, 2, 0), {40, 2}, H5T_IEEE_F32LE);
                 }),
            File("width") + ": data/demo_1/obs/eef: 2 columns where data/demo_0 has 3");
  LoadOptions o = RobomimicOptions();
  o.hdf5_action_columns = {0, 7};
  EXPECT_EQ(Load(
                "column", [](H5Writer&) {}, o),
            File("column") + ": data/demo_0/actions: action column 7 out of range (7 columns)");
  const std::string nan = Load("nan", [](H5Writer& w) {
    std::vector<double> v = Values(40, 3, 0);
    v[5 * 3 + 1] = std::nan("");
    w.Delete("data/demo_1/obs/eef");
    w.Write("data/demo_1/obs/eef", v, {40, 3}, H5T_IEEE_F32LE);
  });
  EXPECT_EQ(nan, File("nan") + ": non-finite value (NaN or Inf) in episode 1 at frame 5");
}

}  // namespace
}  // namespace pcid::eval
