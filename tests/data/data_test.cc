#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "eval/data/dataset.h"
#include "eval/data/simulator.h"
#include "eval/data/zarr.h"
#include "predictors/pd_plant.h"
#include "tests/common/test_util.h"
#include "tests/common/zarr_writer.h"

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

// A fresh valid one-episode replay named `name` under `base`; returns its root.
std::string FreshReplay(const std::string& base, const std::string& name) {
  const std::string root = base + "/" + name + ".zarr";
  WriteReplay(root, {Ramp(40, 0)}, {Ramp(40, 1)});
  return root;
}

// A missing array is named by its .zarray file.
void ExpectMissingArrayRejected(const std::string& base, const LoadOptions& o) {
  const std::string r = FreshReplay(base, "missing");
  fs::remove_all(r + "/data/action");
  EXPECT_NE(testing::MessageOf<DataError>([&] {
              LoadDataset(r, o);
            }).find("data/action/.zarray: missing"),
            std::string::npos);
}

// Integer and unsupported dtypes are rejected.
void ExpectBadDtypesRejected(const std::string& base, const LoadOptions& o) {
  const std::string r = FreshReplay(base, "dtype");
  WriteZarrArray(r, "data/state", Ramp(40, 0), {40, 2}, {7, 2}, "<i8");
  EXPECT_NE(testing::MessageOf<DataError>([&] { LoadDataset(r, o); }).find("float dtype"),
            std::string::npos);
  WriteText(r + "/data/state/.zarray",
            R"({"chunks":[7,2],"compressor":null,"dtype":"<c16","fill_value":0,"filters":null,)"
            R"("order":"C","shape":[40,2],"zarr_format":2})");
  EXPECT_NE(
      testing::MessageOf<DataError>([&] { LoadDataset(r, o); }).find("unsupported dtype '<c16'"),
      std::string::npos);
}

// A 1-D action, an out-of-range selected column and a short action array are rejected.
void ExpectBadShapesRejected(const std::string& base, const LoadOptions& o) {
  const std::string r = FreshReplay(base, "shape");
  std::vector<double> flat(40, 1.0);
  WriteZarrArray(r, "data/action", flat, {40}, {7}, "<f4");
  EXPECT_NE(testing::MessageOf<DataError>([&] {
              LoadDataset(r, o);
            }).find("data/action: action must be 2-D"),
            std::string::npos);
  LoadOptions cols = o;
  cols.zarr_action_columns = {0, 2};
  WriteZarrArray(r, "data/action", Ramp(40, 0), {40, 2}, {7, 2}, "<f4");
  EXPECT_NE(testing::MessageOf<DataError>([&] {
              LoadDataset(r, cols);
            }).find("action column 2 out of range (2 columns)"),
            std::string::npos);
  WriteZarrArray(r, "data/action", Ramp(39, 0), {39, 2}, {7, 2}, "<f4");
  EXPECT_NE(
      testing::MessageOf<DataError>([&] { LoadDataset(r, o); }).find("episode_ends ends at 40"),
      std::string::npos);
}

// Truncated, corrupted and missing chunks are rejected, naming the chunk.
void ExpectDamagedChunksRejected(const std::string& base, const LoadOptions& o) {
  {
    const std::string r = FreshReplay(base, "truncated");
    const std::string chunk = r + "/data/state/2.0";
    fs::resize_file(chunk, fs::file_size(chunk) - 5);
    const std::string msg = testing::MessageOf<DataError>([&] { LoadDataset(r, o); });
    EXPECT_NE(msg.find("data/state/2.0"), std::string::npos) << msg;
    EXPECT_NE(msg.find("corrupt or truncated"), std::string::npos) << msg;
  }
  {
    // A chunk large and smooth enough that blosc really compresses it (tiny chunks are stored
    // verbatim inside the blosc frame, where flipped bytes are just other numbers).
    const std::string r = FreshReplay(base, "corrupt");
    WriteZarrArray(r, "data/state", Ramp(40, 0), {40, 2}, {40, 2}, "<f4");
    const std::string chunk = r + "/data/state/0.0";
    std::string bytes;
    {
      std::ifstream in(chunk, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    for (std::size_t i = 16; i < bytes.size(); ++i) bytes[i] = static_cast<char>(~bytes[i]);
    WriteText(chunk, bytes);
    const std::string msg = testing::MessageOf<DataError>([&] { LoadDataset(r, o); });
    EXPECT_NE(msg.find("data/state/0.0"), std::string::npos) << msg;
  }
  const std::string r = FreshReplay(base, "nochunk");
  fs::remove(r + "/data/state/3.0");
  EXPECT_NE(testing::MessageOf<DataError>([&] { LoadDataset(r, o); }).find("chunk missing"),
            std::string::npos);
}

// A non-finite value and invalid JSON metadata are rejected.
void ExpectBadContentRejected(const std::string& base, const LoadOptions& o) {
  {
    const std::string r = FreshReplay(base, "nan");
    std::vector<double> s = Ramp(40, 0);
    s[17] = std::nan("");
    WriteZarrArray(r, "data/state", s, {40, 2}, {7, 2}, "<f4");
    EXPECT_NE(testing::MessageOf<DataError>([&] { LoadDataset(r, o); }).find("non-finite value"),
              std::string::npos);
  }
  const std::string r = FreshReplay(base, "json");
  WriteText(r + "/meta/episode_ends/.zarray", "{not json");
  EXPECT_NE(testing::MessageOf<DataError>([&] { LoadDataset(r, o); }).find("not valid JSON"),
            std::string::npos);
}

TEST(Zarr, RejectsBadInputWithFileAndReason) {
  const std::string base = MakeTempDir("pcid-zarr-bad");
  LoadOptions o;
  ExpectMissingArrayRejected(base, o);
  ExpectBadDtypesRejected(base, o);
  ExpectBadShapesRejected(base, o);
  ExpectDamagedChunksRejected(base, o);
  ExpectBadContentRejected(base, o);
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
    const std::string msg =
        testing::MessageOf<DataError>([&] { LoadDataset(dir + "/" + name + ".csv", o); });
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
  EXPECT_FALSE(a[0].z.rows() == c[0].z.rows() && a[0].z == c[0].z);  // another seed, other data
  // Frames obey the PD law from zero initial velocity: the plant model of predictors/, replaying
  // the goals, reproduces the simulator's positions bit for bit.
  const Episode& e = a[3];
  Eigen::Vector2d x = e.z.row(0).transpose(), v = Eigen::Vector2d::Zero();
  for (Eigen::Index t = 0; t + 1 < e.frames(); ++t) {
    const Eigen::Vector2d goal = e.a.row(t).transpose();
    predictors::PdPlantStep<double>(100.0, 20.0, {}, goal, x, v);
    ASSERT_EQ(x.transpose(), e.z.row(t + 1));
  }
}

TEST(Simulator, ThreeDimensionalVariantWithPerCoordinateGains) {
  SimulatorOptions o;
  o.episodes = 4;
  o.dims = 3;
  o.kp_per_coordinate = {80, 100, 120};
  o.kv_per_coordinate = {15, 20, 25};
  std::string error;
  ASSERT_TRUE(o.IsValid(&error)) << error;
  const auto eps = SimulateEpisodes(o, 2);
  for (const Episode& e : eps) {
    ASSERT_EQ(e.z.cols(), 3);
    ASSERT_EQ(e.a.cols(), 3);
    EXPECT_GE(e.a.minCoeff(), o.margin);
    EXPECT_LE(e.a.maxCoeff(), o.workspace - o.margin);
  }
  // Each coordinate follows its own gains: coordinate c replayed alone with (kp_c, kv_c).
  const Episode& e = eps[1];
  for (int c = 0; c < 3; ++c) {
    Eigen::Vector2d x(e.z(0, c), 0.0), v = Eigen::Vector2d::Zero();
    for (Eigen::Index t = 0; t + 1 < e.frames(); ++t) {
      const Eigen::Vector2d goal(e.a(t, c), 0.0);
      predictors::PdPlantStep<double>(o.kp_per_coordinate[std::size_t(c)],
                                      o.kv_per_coordinate[std::size_t(c)], {}, goal, x, v);
      ASSERT_EQ(x[0], e.z(t + 1, c)) << "coordinate " << c << " frame " << t;
    }
  }
  // The 2-D simulator's data do not depend on the variant's existence: d = 2 draws as before.
  SimulatorOptions two;
  two.episodes = 4;
  EXPECT_EQ(SimulateDataset(two, 2, {}).source, "simulator:seed=2");
  EXPECT_EQ(SimulateDataset(o, 2, {}).source, "simulator:seed=2:dims=3");
  o.kp_per_coordinate = {1, 2};
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("simulator.kp_per_coordinate"), std::string::npos);
}

TEST(Zarr, SelectedColumnsGiveAnyStateAndCommandDimension) {
  const std::string root = MakeTempDir("pcid-zarr-cols") + "/r.zarr";
  std::vector<double> state, action;
  for (int t = 0; t < 40; ++t) {
    for (int c = 0; c < 5; ++c) state.push_back(100 * c + t);
    for (int c = 0; c < 3; ++c) action.push_back(-10 * c - t);
  }
  WriteText(root + "/.zgroup", "{\"zarr_format\": 2}");
  WriteZarrArray(root, "data/state", state, {40, 5}, {16, 5}, "<f8");
  WriteZarrArray(root, "data/action", action, {40, 3}, {16, 3}, "<f4");
  WriteZarrArray(root, "meta/episode_ends", {40}, {1}, {1}, "<i8");
  LoadOptions o;
  o.zarr_state_columns = {4, 0, 2};
  o.zarr_action_columns = {1};
  const Dataset d = LoadDataset(root, o);
  ASSERT_EQ(d.episodes.size(), 1u);
  EXPECT_EQ(d.state_dim, 3);
  EXPECT_EQ(d.command_dim, 1);
  EXPECT_EQ(d.episodes[0].z(7, 0), 407);
  EXPECT_EQ(d.episodes[0].z(7, 1), 7);
  EXPECT_EQ(d.episodes[0].z(7, 2), 207);
  EXPECT_EQ(d.episodes[0].a(7, 0), -17);
  o.zarr_action_columns = {};  // every column
  EXPECT_EQ(LoadDataset(root, o).command_dim, 3);
}

}  // namespace
}  // namespace pcid::eval

namespace pcid::eval {
namespace {

TEST(Dataset, AngleColumnsAreUnwrappedAlongEachEpisode) {
  constexpr double kTwoPi = 2 * 3.14159265358979323846;
  Episode e;
  e.id = 3;
  e.z.resize(4, 2);
  e.z << 1, 6.2, 2, 0.05, 3, 6.25, 4, 0.1;  // column 1 wraps at 2 pi twice
  e.a = Eigen::MatrixXd::Zero(4, 1);
  LoadOptions options;
  options.angle_columns = {1};
  options.min_frames = 2;
  Dataset out;
  FinishDataset({e}, options, "test", out);
  const Eigen::MatrixXd& z = out.episodes.at(0).z;
  EXPECT_EQ(z(0, 1), 6.2);  // frame 0 keeps its value
  EXPECT_NEAR(z(1, 1), 0.05 + kTwoPi, 1e-12);
  EXPECT_NEAR(z(2, 1), 6.25, 1e-12);
  EXPECT_NEAR(z(3, 1), 0.1 + kTwoPi, 1e-12);
  EXPECT_EQ(z.col(0), e.z.col(0));  // other columns untouched
  options.angle_columns = {2};
  try {
    FinishDataset({e}, options, "test", out);
    ADD_FAILURE() << "a column past the state was accepted";
  } catch (const DataError& err) {
    EXPECT_NE(std::string(err.what()).find("data.angle_columns names state column 2"),
              std::string::npos);
  }
}

// data.repeat: R copies of every episode, copy 0 the episode as read, the others new episodes
// with independent noise of sd repeat_noise, the same for the same seed; max_frames caps them all.
namespace {

Dataset RepeatSource() {
  SimulatorOptions sim;
  sim.episodes = 20;
  return SimulateDataset(sim, 3, LoadOptions{});
}

Dataset Repeated(const Dataset& original, const LoadOptions& options, std::uint64_t seed) {
  Dataset data = original;
  RepeatEpisodes(data, options, seed);
  return data;
}

}  // namespace

TEST(Dataset, RepeatedEpisodesAreNoisyCopiesWithTheirOwnIds) {
  const Dataset original = RepeatSource();
  LoadOptions options;
  const Dataset once = Repeated(original, options, 7);  // repeat = 1: untouched
  EXPECT_EQ(once.source, original.source);
  ASSERT_EQ(once.episodes.size(), original.episodes.size());

  options.repeat = 3;
  options.repeat_noise = 0.5;
  const Dataset data = Repeated(original, options, 7);
  const std::size_t n = original.episodes.size();
  ASSERT_EQ(data.episodes.size(), 3 * n);
  EXPECT_EQ(data.frames_read, 3 * original.frames_read);
  EXPECT_EQ(data.episodes_read, 3 * original.episodes_read);
  std::set<std::int64_t> ids;
  for (const Episode& e : data.episodes) ids.insert(e.id);
  EXPECT_EQ(ids.size(), 3 * n);
  std::vector<std::vector<double>> noise(3);
  for (std::size_t r = 0; r < 3; ++r) {
    for (std::size_t i = 0; i < n; ++i) {
      const Episode& e = original.episodes[i];
      const Episode& c = data.episodes[r * n + i];
      ASSERT_EQ(c.frames(), e.frames());
      if (r == 0) {
        EXPECT_EQ(c.id, e.id);
        EXPECT_EQ(c.z, e.z);
        EXPECT_EQ(c.a, e.a);
      }
      for (const auto& [copied, read] : {std::pair(&c.z, &e.z), std::pair(&c.a, &e.a)}) {
        const Eigen::MatrixXd d = *copied - *read;
        noise[r].insert(noise[r].end(), d.data(), d.data() + d.size());
      }
    }
  }
  const Eigen::Map<const Eigen::ArrayXd> one(noise[1].data(), std::ssize(noise[1]));
  const Eigen::Map<const Eigen::ArrayXd> two(noise[2].data(), std::ssize(noise[2]));
  EXPECT_NEAR(one.mean(), 0.0, 0.03);  // about 10,000 values
  EXPECT_NEAR(std::sqrt(one.square().mean()), 0.5, 0.02);
  EXPECT_NEAR((one * two).mean(), 0.0, 0.01);  // copies 1 and 2 draw independently
}

TEST(Dataset, RepeatedEpisodesFollowTheSeedAndTheFramesCap) {
  const Dataset original = RepeatSource();
  const std::size_t n = original.episodes.size();
  LoadOptions options;
  options.repeat = 3;
  const Dataset data = Repeated(original, options, 7);
  const Dataset again = Repeated(original, options, 7);
  const Dataset other = Repeated(original, options, 8);
  for (std::size_t k = 0; k < 3 * n; ++k) {
    EXPECT_EQ(again.episodes[k].z, data.episodes[k].z);
    EXPECT_EQ(again.episodes[k].a, data.episodes[k].a);
  }
  EXPECT_NE(other.episodes[n].z, data.episodes[n].z);

  options.max_frames = original.frames_read + original.episodes[0].frames() + 10;
  const Dataset capped = Repeated(original, options, 7);
  EXPECT_EQ(capped.frames_read, options.max_frames);
  EXPECT_EQ(capped.episodes.size(), n + 1);  // the 10-frame start of a second copy is dropped
  EXPECT_EQ(capped.episodes_dropped_short, 1);
}

TEST(Dataset, RepeatOptionsOutOfRangeAreRefusedByName) {
  LoadOptions options;
  std::string error;
  options.repeat = 0;
  EXPECT_FALSE(options.IsValid(&error));
  EXPECT_NE(error.find("data.repeat must be >= 1"), std::string::npos);
  options.repeat = 2;
  for (double bad : {-0.1, std::nan("")}) {
    options.repeat_noise = bad;
    EXPECT_FALSE(options.IsValid(&error));
    EXPECT_NE(error.find("data.repeat_noise"), std::string::npos);
  }
}

TEST(RealData, BlockAngleUnwrapsToAContinuousStream) {
  PCID_REQUIRE_REAL_DATA(dir);
  LoadOptions options;
  options.zarr_state_columns = {0, 1, 2, 3, 4};
  options.angle_columns = {4};
  const Dataset data = LoadDataset(dir + "/pusht_cchi_v7_replay.zarr", options);
  double largest_step = 0;
  for (const Episode& e : data.episodes) {
    for (Eigen::Index t = 1; t < e.frames(); ++t) {
      largest_step = std::max(largest_step, std::abs(e.z(t, 4) - e.z(t - 1, 4)));
    }
  }
  EXPECT_LT(largest_step, 1.0);  // recorded wraps jump by 2 pi; the block turns far less a step
}

}  // namespace
}  // namespace pcid::eval
