#include "eval/config.h"

#include <gtest/gtest.h>

#include "eval/run_command.h"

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
  EXPECT_EQ(paper.direct.fit.minimizer, "lbfgs");
  const Config def = LoadConfigFile(std::string(PCID_SOURCE_DIR) + "/configs/pusht.toml");
  EXPECT_EQ(ToToml(def), ToToml(DefaultConfig()));
  EXPECT_EQ(def.ensemble_members, 5);
  EXPECT_EQ(def.trigger.score, "d_max");
  EXPECT_DOUBLE_EQ(def.channels.lambda, 0.03);
  EXPECT_DOUBLE_EQ(def.channels.spread_margin, 1.20);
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
  EXPECT_NE(ErrorOf("[trigger]\nscore = \"nothing\"\n").find("trigger.score"), std::string::npos);
  EXPECT_NE(ErrorOf("[history]\nlinear_skip = 3\n").find("expected true or false"),
            std::string::npos);
}

}  // namespace
}  // namespace pcid::eval
