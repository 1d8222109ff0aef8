#include "eval/config/config.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "stats/random.h"

namespace pcid::eval {
namespace {

std::string ErrorOf(const std::string& toml) {
  try {
    ParseConfig(toml, "test.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no ConfigError)";
}

TEST(Config, DefaultIsThePapersProtocol) {
  const Config c = DefaultConfig();
  EXPECT_EQ(c.protocol.name, "fixed");
  EXPECT_EQ(c.protocol.calibration_windows, 600);
  EXPECT_EQ(c.protocol.nominal_windows, 700);
  EXPECT_EQ(c.protocol.windows_per_cell, 175);
  EXPECT_EQ(c.protocol.rho, (std::vector<double>{0.5, 1.0, 1.5, 2.0, 2.5}));
  EXPECT_EQ(c.protocol.families.size(), 6u);
  EXPECT_EQ(c.load.max_frames, 80000);
  EXPECT_DOUBLE_EQ(c.split.train, 0.70);
  EXPECT_DOUBLE_EQ(c.split.calibration, 0.15);
  EXPECT_DOUBLE_EQ(c.scores.margin, 1.25);
  EXPECT_DOUBLE_EQ(c.scores.quantile, 0.995);
  EXPECT_DOUBLE_EQ(c.scores.epsilon, 1e-6);
  EXPECT_TRUE(c.data.empty());
  // The built-in file and the struct defaults agree: an empty config is the same config.
  EXPECT_EQ(ToToml(c), ToToml(ParseConfig("", "empty")));
}

TEST(Config, ShippedConfigFilesParse) {
  const Config paper =
      LoadConfigFile(std::string(PCID_SOURCE_DIR) + "/configs/pusht_paper_arch.toml");
  EXPECT_EQ(paper.ensemble.hidden, (std::vector<int>{256, 256, 256, 256}));
  EXPECT_EQ(paper.ensemble.activation, "silu");
  EXPECT_EQ(paper.direct.hidden.size(), 5u);
  EXPECT_EQ(paper.direct.fit.minimizer_type, ceres::LINE_SEARCH);
  EXPECT_EQ(paper.direct.fit.line_search_direction_type, ceres::LBFGS);
  const Config def = LoadConfigFile(std::string(PCID_SOURCE_DIR) + "/configs/pusht.toml");
  EXPECT_EQ(ToToml(def), ToToml(DefaultConfig()));
  EXPECT_EQ(def.ensemble_members, 5);
  EXPECT_EQ(def.trigger.score, "d_max");
  EXPECT_DOUBLE_EQ(def.channels.lambda, 0.03);
  EXPECT_DOUBLE_EQ(def.channels.spread_margin, 1.20);
}

// Sentinel's preset is the block configuration with Sentinel's closed-loop protocol: every other
// key equal, so its offline rows are the block run's.
TEST(Config, SentinelPresetIsTheBlockConfigWithSentinelsClosedLoop) {
  Config sentinel = LoadConfigFile(std::string(PCID_SOURCE_DIR) + "/configs/pusht_sentinel.toml");
  Config block = LoadConfigFile(std::string(PCID_SOURCE_DIR) + "/configs/pusht_block.toml");
  EXPECT_EQ(sentinel.closed_loop.shifts,
            (std::vector<std::string>{"none", "block_scale_uniform", "block_scale_xy"}));
  EXPECT_EQ(sentinel.closed_loop.levels, (std::vector<double>{1.0, 1.3, 2.0}));
  EXPECT_EQ(sentinel.closed_loop.episodes, 50);
  EXPECT_EQ(sentinel.closed_loop.episode.max_steps, 300);
  sentinel.closed_loop = block.closed_loop;
  EXPECT_EQ(ToToml(sentinel), ToToml(block));
}

TEST(Config, RoundTripsThroughToml) {
  Config c = ParseConfig("seed = 9\n[protocol]\nname = \"rerun\"\nrho = [0.25, 3.0]\n", "t");
  const Config d = ParseConfig(ToToml(c), "round trip");
  EXPECT_EQ(ToToml(c), ToToml(d));
  EXPECT_EQ(d.seed, 9u);
  EXPECT_EQ(d.protocol.name, "rerun");
  EXPECT_EQ(d.protocol.rho, (std::vector<double>{0.25, 3.0}));
}

TEST(Config, RejectsUnknownAndOutOfRangeKeys) {
  EXPECT_NE(ErrorOf("sed = 1\n").find("test.toml: sed: unknown key"), std::string::npos);
  EXPECT_NE(ErrorOf("[protocol]\nwindows = 3\n").find("protocol.windows: unknown key"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[protocol]\nname = \"both\"\n").find("protocol.name"), std::string::npos);
  EXPECT_NE(ErrorOf("[protocol]\nrho = [0.5, 30.0]\n").find("protocol.rho"), std::string::npos);
  EXPECT_NE(ErrorOf("[protocol]\nrho = [-1.0]\n").find("protocol.rho"), std::string::npos);
  EXPECT_NE(ErrorOf("[protocol]\nfamilies = [\"jitter\"]\n").find("unknown family"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[split]\norder = \"random\"\n").find("split.order"), std::string::npos);
  EXPECT_NE(ErrorOf("[split]\ntrain = 0.9\ncalibration = 0.2\n").find("split.train"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[data]\nmax_frames = 10\n").find("data.max_frames"), std::string::npos);
  EXPECT_NE(ErrorOf("[protocol]\nnominal_windows = \"many\"\n").find("expected an integer"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[protocol\n").find("test.toml:1"), std::string::npos);
  EXPECT_NE(ErrorOf("data = 3\n").find("expected a table"), std::string::npos);
  EXPECT_NE(ErrorOf("[ensemble]\nmembers = 1\n").find("ensemble.members"), std::string::npos);
  EXPECT_NE(ErrorOf("[ensemble]\nactivation = \"relu\"\n").find("ensemble.activation"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[direct]\nminimizer = \"adam\"\n").find("direct.minimizer"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf("[ensemble]\nlinear_solver = \"sparse_schur\"\n").find("ensemble.linear_solver"),
      std::string::npos);
  EXPECT_NE(ErrorOf("[ensemble]\nbatch_size = 0\n").find("ensemble.batch_size must be >= 1"),
            std::string::npos);
  EXPECT_NE(ErrorOf("[plant]\nsubsteps = 0\n").find("plant.substeps"), std::string::npos);
  EXPECT_NE(ErrorOf("seed = -3\n").find("seed: must be >= 0"), std::string::npos);
  EXPECT_NE(ErrorOf("[protocol]\nhorizon = 8\n").find("protocol.horizon"), std::string::npos);
  EXPECT_NE(ErrorOf("[trigger]\nscore = \"nothing\"\n").find("trigger.score"), std::string::npos);
  EXPECT_NE(ErrorOf("[history]\nlinear_skip = 3\n").find("expected true or false"),
            std::string::npos);
}

// Ceres' own names are accepted (any case) through its StringTo... conversions, and the two usual
// choices also by their old names.
TEST(Config, MinimizersUseCeresNames) {
  Config c = ParseConfig(
      "[ensemble]\nminimizer = \"LINE_SEARCH\"\nline_search_direction = \"bfgs\"\n"
      "[history]\nminimizer = \"trust_region\"\ntrust_region_strategy = \"dogleg\"\n"
      "linear_solver = \"dense_qr\"\n[direct]\nminimizer = \"levenberg_marquardt\"\n",
      "t");
  EXPECT_EQ(c.ensemble.fit.minimizer_type, ceres::LINE_SEARCH);
  EXPECT_EQ(c.ensemble.fit.line_search_direction_type, ceres::BFGS);
  EXPECT_EQ(c.history.fit.trust_region_strategy_type, ceres::DOGLEG);
  EXPECT_EQ(c.history.fit.linear_solver_type, ceres::DENSE_QR);
  EXPECT_EQ(c.direct.fit.minimizer_type, ceres::TRUST_REGION);
  EXPECT_EQ(c.direct.fit.trust_region_strategy_type, ceres::LEVENBERG_MARQUARDT);
  EXPECT_EQ(ParseConfig(ToToml(c), "round trip"), c);
}

// Every value a valid config can hold survives ToToml and ParseConfig, seeds up to 2^63 - 1
// included; larger seeds are refused (TOML and SQLite hold signed 64-bit integers).
TEST(Config, RoundTripHoldsForEveryValidValue) {
  stats::Rng rng(2026);
  const std::vector<std::uint64_t> edge_seeds = {0, 1, kMaxSeed - 1, kMaxSeed};
  for (int trial = 0; trial < 300; ++trial) {
    Config c = DefaultConfig();
    c.seed = trial < 4 ? edge_seeds[std::size_t(trial)] : rng.Next() >> 1;
    c.simulator_seed = rng.Next() >> 1;
    c.label = "hypothesis " + std::to_string(trial) + " \"quoted\" \\ back";
    c.split.train = 0.3 + 0.4 * rng.Uniform();
    c.split.calibration = 0.05 + 0.2 * rng.Uniform();
    c.scores.epsilon = std::ldexp(1.0 + rng.Uniform(), -20 - int(rng.UniformInt(0, 20)));
    c.protocol.name = rng.Uniform() < 0.5 ? "fixed" : "rerun";
    c.protocol.horizon = static_cast<int>(rng.UniformInt(16, 64));
    c.protocol.rho = {rng.Uniform() * 3 + 0.01, 3.5 + rng.Uniform() * (c.protocol.horizon - 11.5)};
    c.ensemble.hidden = {int(rng.UniformInt(1, 300)), int(rng.UniformInt(1, 300))};
    c.ensemble.fit.function_tolerance = rng.Uniform() * 1e-3;
    c.direct.fit.minimizer_type = rng.Uniform() < 0.5 ? ceres::LINE_SEARCH : ceres::TRUST_REGION;
    c.load.zarr_action_columns = {int(rng.UniformInt(0, 9))};
    c.simulator.dims = static_cast<int>(rng.UniformInt(1, 5));
    c.simulator.kp_per_coordinate.assign(std::size_t(c.simulator.dims), 10 + rng.Uniform() * 90);
    c.simulator.min_frames = c.protocol.horizon + 1 + rng.UniformInt(0, 20);
    c.simulator.max_frames = c.simulator.min_frames + rng.UniformInt(0, 100);
    c.intervals.level = 0.5 + 0.49 * rng.Uniform();
    c.trigger.score = rng.Uniform() < 0.5 ? "d_rms" : "r_spread";
    // d_consist's splits [h, k] must fit the drawn horizon (h + k <= K): 1 to 4 distinct ones.
    c.consistency.splits.clear();
    for (int q = 0, n = int(rng.UniformInt(1, 4)); q < n; ++q) {
      const int h = int(rng.UniformInt(1, c.protocol.horizon - 1));
      const std::vector<int> split = {h, int(rng.UniformInt(1, c.protocol.horizon - h))};
      if (std::find(c.consistency.splits.begin(), c.consistency.splits.end(), split) ==
          c.consistency.splits.end()) {
        c.consistency.splits.push_back(split);
      }
    }
    c.consistency.margin = 1.0 + rng.Uniform();
    c.consistency.quantile = 0.5 + 0.5 * rng.Uniform();
    c.variable_horizon.hidden = {int(rng.UniformInt(1, 64))};
    c.variable_horizon.fit.l2 = rng.Uniform() * 1e-2;
    c.limits.state_lower = {-rng.Uniform() * 100};
    c.limits.state_upper = {1 + rng.Uniform() * 1000};
    c.limits.max_step = rng.Uniform() < 0.5 ? 0.0 : rng.Uniform() * 50;
    if (rng.Uniform() < 0.3) c.limits.command_lower = c.limits.command_upper = {};
    ValidateConfig(c, "trial");
    const Config back = ParseConfig(ToToml(c), "round trip");
    ASSERT_EQ(back, c) << "trial " << trial << "\n" << ToToml(c);
  }
  Config big = DefaultConfig();
  big.seed = kMaxSeed + 1;
  EXPECT_THROW(ValidateConfig(big, "big"), ConfigError);
  big.seed = ~0ULL;
  EXPECT_THROW(ValidateConfig(big, "big"), ConfigError);
}

// The shipped default file spells out every key the key table knows.
TEST(Config, ShippedDefaultListsEveryKey) {
  std::ifstream in(std::string(PCID_SOURCE_DIR) + "/configs/pusht.toml");
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  for (const std::string& key : ConfigKeys()) {
    const std::size_t dot = key.find('.');
    const std::string name = dot == std::string::npos ? key : key.substr(dot + 1);
    const std::string section = dot == std::string::npos ? "" : "[" + key.substr(0, dot) + "]";
    const std::size_t at = section.empty() ? 0 : text.find(section);
    ASSERT_NE(at, std::string::npos) << section;
    const std::size_t next = text.find("\n[", at + 1);
    const std::string block =
        text.substr(at, next == std::string::npos ? std::string::npos : next - at);
    EXPECT_NE(block.find("\n" + name + " ="), std::string::npos) << key;
  }
}

}  // namespace
}  // namespace pcid::eval
