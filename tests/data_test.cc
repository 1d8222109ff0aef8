#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "eval/dataset.h"
#include "eval/simulator.h"
#include "tests/test_util.h"

namespace pcid::eval {
namespace {
namespace fs = std::filesystem;
using testing::MakeTempDir;
using testing::WriteReplay;
using testing::WriteText;
using testing::WriteZarrArray;

std::vector<double> Ramp(int frames, double offset) {
  std::vector<double> v;
  for (int t = 0; t < frames; ++t) {
    v.push_back(offset + t);
    v.push_back(offset - 0.5 * t);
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

TEST(Zarr, ReadsReplayBufferFixture) {
  const std::string root = MakeTempDir("pcid-zarr") + "/r.zarr";
  WriteReplay(root, {Ramp(40, 0), Ramp(10, 100), Ramp(35, 200)},
              {Ramp(40, 1), Ramp(10, 101), Ramp(35, 201)});
  LoadOptions o;
  const Dataset d = LoadDataset(root, o);
  ASSERT_EQ(d.episodes.size(), 2u);  // the 10-frame episode is dropped
  EXPECT_EQ(d.episodes_dropped_short, 1);
  EXPECT_EQ(d.frames_read, 85);
  EXPECT_EQ(d.episodes[0].id, 0);
  EXPECT_EQ(d.episodes[1].id, 2);
  EXPECT_EQ(d.episodes[1].frames(), 35);
  EXPECT_EQ(d.episodes[1].z(3, 0), 203.0);
  EXPECT_EQ(d.episodes[1].z(3, 1), 198.5);
  EXPECT_EQ(d.episodes[1].a(34, 0), 235.0);
  EXPECT_EQ(d.sha256.size(), 64u);

  o.max_frames = 60;  // 40 + 10 + the first 10 frames of the third episode (then dropped)
  const Dataset t = LoadDataset(root, o);
  EXPECT_EQ(t.frames_read, 60);
  EXPECT_EQ(t.episodes.size(), 1u);
  EXPECT_EQ(t.episodes_dropped_short, 2);
}

TEST(Zarr, RejectsBadInputWithFileAndReason) {
  const std::string base = MakeTempDir("pcid-zarr-bad");
  auto fresh = [&](const std::string& name) {
    const std::string root = base + "/" + name + ".zarr";
    WriteReplay(root, {Ramp(40, 0)}, {Ramp(40, 1)});
    return root;
  };
  LoadOptions o;
  {
    const std::string r = fresh("missing");
    fs::remove_all(r + "/data/action");
    EXPECT_NE(ErrorOf([&] { LoadDataset(r, o); }).find("data/action/.zarray: missing"),
              std::string::npos);
  }
  {
    const std::string r = fresh("dtype");
    WriteZarrArray(r, "data/state", Ramp(40, 0), {40, 2}, {7, 2}, "<i8");
    EXPECT_NE(ErrorOf([&] { LoadDataset(r, o); }).find("float dtype"), std::string::npos);
    WriteText(r + "/data/state/.zarray",
              R"({"chunks":[7,2],"compressor":null,"dtype":"<c16","fill_value":0,"filters":null,)"
              R"("order":"C","shape":[40,2],"zarr_format":2})");
    EXPECT_NE(ErrorOf([&] { LoadDataset(r, o); }).find("unsupported dtype '<c16'"),
              std::string::npos);
  }
  {
    const std::string r = fresh("shape");
    std::vector<double> three(120, 1.0);
    WriteZarrArray(r, "data/action", three, {40, 3}, {7, 3}, "<f4");
    EXPECT_NE(ErrorOf([&] { LoadDataset(r, o); }).find("shape [frames, 2]"), std::string::npos);
    WriteZarrArray(r, "data/action", Ramp(39, 0), {39, 2}, {7, 2}, "<f4");
    EXPECT_NE(ErrorOf([&] { LoadDataset(r, o); }).find("episode_ends ends at 40"),
              std::string::npos);
  }
  {
    const std::string r = fresh("truncated");
    const std::string chunk = r + "/data/state/2.0";
    fs::resize_file(chunk, fs::file_size(chunk) - 5);
    const std::string msg = ErrorOf([&] { LoadDataset(r, o); });
    EXPECT_NE(msg.find("data/state/2.0"), std::string::npos) << msg;
    EXPECT_NE(msg.find("corrupt or truncated"), std::string::npos) << msg;
  }
  {
    // A chunk large and smooth enough that blosc really compresses it (tiny chunks are stored
    // verbatim inside the blosc frame, where flipped bytes are just other numbers).
    const std::string r = fresh("corrupt");
    WriteZarrArray(r, "data/state", Ramp(40, 0), {40, 2}, {40, 2}, "<f4");
    const std::string chunk = r + "/data/state/0.0";
    std::string bytes;
    {
      std::ifstream in(chunk, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    for (std::size_t i = 16; i < bytes.size(); ++i) bytes[i] = static_cast<char>(~bytes[i]);
    WriteText(chunk, bytes);
    const std::string msg = ErrorOf([&] { LoadDataset(r, o); });
    EXPECT_NE(msg.find("data/state/0.0"), std::string::npos) << msg;
  }
  {
    const std::string r = fresh("nochunk");
    fs::remove(r + "/data/state/3.0");
    EXPECT_NE(ErrorOf([&] { LoadDataset(r, o); }).find("chunk missing"), std::string::npos);
  }
  {
    const std::string r = fresh("nan");
    std::vector<double> s = Ramp(40, 0);
    s[17] = std::nan("");
    WriteZarrArray(r, "data/state", s, {40, 2}, {7, 2}, "<f4");
    EXPECT_NE(ErrorOf([&] { LoadDataset(r, o); }).find("non-finite value"), std::string::npos);
  }
  {
    const std::string r = fresh("json");
    WriteText(r + "/meta/episode_ends/.zarray", "{not json");
    EXPECT_NE(ErrorOf([&] { LoadDataset(r, o); }).find("not valid JSON"), std::string::npos);
  }
}

TEST(Csv, ReadsHeaderDrivenColumnsAndRejectsBadRows) {
  const std::string dir = MakeTempDir("pcid-csv");
  std::string good =
      "frame_index,episode_index,action.0,action.1,observation.state.0,"
      "observation.state.1\n";
  for (int e = 0; e < 2; ++e) {
    for (int t = 0; t < 34; ++t) {
      good += std::to_string(t) + "," + std::to_string(e) + "," + std::to_string(t + 1) + ",2," +
              std::to_string(t) + ".5,-1\n";
    }
  }
  WriteText(dir + "/good.csv", good);
  LoadOptions o;
  const Dataset d = LoadDataset(dir + "/good.csv", o);
  ASSERT_EQ(d.episodes.size(), 2u);
  EXPECT_EQ(d.episodes[1].z(4, 0), 4.5);
  EXPECT_EQ(d.episodes[1].a(4, 0), 5.0);

  auto bad = [&](const std::string& name, std::string text, const std::string& expect) {
    WriteText(dir + "/" + name + ".csv", text);
    const std::string msg = ErrorOf([&] { LoadDataset(dir + "/" + name + ".csv", o); });
    EXPECT_NE(msg.find(expect), std::string::npos) << name << ": " << msg;
    EXPECT_NE(msg.find(name + ".csv"), std::string::npos) << msg;
  };
  const std::string header = good.substr(0, good.find('\n') + 1);
  bad("columns", header + "0,0,1,2,3\n", "row has 5 columns, header has 6");
  bad("numeric", header + "0,0,1,2,abc,4\n", "'abc' is not a number");
  bad("ids", header + "0,0,1,2,3,4\n0,2,1,2,3,4\n", "episode ids are not contiguous");
  bad("frames", header + "0,0,1,2,3,4\n2,0,1,2,3,4\n", "frame index 2 where 1 was expected");
  bad("nan", header + "0,0,1,2,nan,4\n", "non-finite");
  bad("header", "a,b,c\n1,2,3\n", "no column 'episode_index'");
  o.csv_state_columns = {"x", "y"};
  bad("named", header + "0,0,1,2,3,4\n", "no column 'x'");
}

TEST(RealData, ZarrAndCsvGiveIdenticalEpisodes) {
  PCID_REQUIRE_REAL_DATA(dir);
  LoadOptions o;
  const Dataset z = LoadDataset(dir + "/pusht_cchi_v7_replay.zarr", o);
  const Dataset c = LoadDataset(dir + "/pusht.csv", o);
  EXPECT_EQ(z.episodes_read, 206);
  EXPECT_EQ(z.frames_read, 25650);
  ASSERT_EQ(z.episodes.size(), c.episodes.size());
  EXPECT_EQ(z.episodes_dropped_short, c.episodes_dropped_short);
  for (std::size_t e = 0; e < z.episodes.size(); ++e) {
    const Episode& a = z.episodes[e];
    const Episode& b = c.episodes[e];
    ASSERT_EQ(a.id, b.id);
    ASSERT_EQ(a.frames(), b.frames());
    // The replay buffer stores float32; the CSV prints each float32 as its shortest decimal, so
    // the two agree exactly once the CSV's doubles are rounded to float32.
    for (Eigen::Index t = 0; t < a.frames(); ++t) {
      for (int k = 0; k < 2; ++k) {
        ASSERT_EQ(static_cast<float>(a.z(t, k)), static_cast<float>(b.z(t, k)))
            << "episode " << a.id << " frame " << t;
        ASSERT_EQ(static_cast<float>(a.a(t, k)), static_cast<float>(b.a(t, k)));
        ASSERT_NEAR(a.z(t, k), b.z(t, k), 1e-4);
      }
    }
  }
  EXPECT_NE(z.sha256, c.sha256);
}

TEST(Simulator, DeterministicPdPusherInsideWorkspace) {
  SimulatorOptions o;
  o.episodes = 12;
  const auto a = SimulateEpisodes(o, 5);
  const auto b = SimulateEpisodes(o, 5);
  const auto c = SimulateEpisodes(o, 6);
  ASSERT_EQ(a.size(), 12u);
  for (std::size_t e = 0; e < a.size(); ++e) {
    EXPECT_EQ(a[e].z, b[e].z);
    EXPECT_EQ(a[e].a, b[e].a);
    EXPECT_GE(a[e].frames(), o.min_frames);
    EXPECT_LE(a[e].frames(), o.max_frames);
    EXPECT_GE(a[e].a.minCoeff(), o.margin);
    EXPECT_LE(a[e].a.maxCoeff(), o.workspace - o.margin);
  }
  EXPECT_NE(a[0].z, c[0].z);
  // Frames obey the PD law from zero initial velocity: replaying the goals reproduces positions.
  const Episode& e = a[3];
  Eigen::Vector2d x = e.z.row(0).transpose(), v = Eigen::Vector2d::Zero();
  for (Eigen::Index t = 0; t + 1 < e.frames(); ++t) {
    const Eigen::Vector2d goal = e.a.row(t).transpose();
    predictors::PdPlantStep<double>(100.0, 20.0, {}, goal, x, v);
    ASSERT_EQ(x.transpose(), e.z.row(t + 1));
  }
}

}  // namespace
}  // namespace pcid::eval
