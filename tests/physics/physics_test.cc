// PushTEnv on hand-made cases: the PD law, contact, coverage, set_state's order and the reset
// draws.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>
#include <sstream>
#include <string>

#include "eval/physics/coverage.h"
#include "eval/physics/pusht.h"

namespace pcid::physics {
namespace {

// A state with the block far from the pusher (and from the walls).
PushTState FarApart() {
  PushTState s;
  s << 80, 80, 300, 300, 0.3;
  return s;
}

TEST(PushTEnv, PusherFollowsThePdLawSubstepBySubstep) {
  PushTEnv env;
  env.Reset(FarApart());
  const Eigen::Vector2d goal(120, 60);
  // Semi-implicit Euler of the reference's law: v += (k_p (g - p) - k_v v) dt, then p += v dt.
  Eigen::Vector2d p(80, 80), v(0, 0);
  for (int step = 0; step < 20; ++step) {
    env.Step(goal);
    for (int i = 0; i < 10; ++i) {
      v += (100.0 * (goal - p) + 20.0 * (Eigen::Vector2d::Zero() - v)) * 0.01;
      p += v * 0.01;
    }
    ASSERT_NEAR((env.State().head<2>() - p).norm(), 0, 1e-9) << "step " << step;
    ASSERT_NEAR((env.PusherVelocity() - v).norm(), 0, 1e-9) << "step " << step;
  }
}

TEST(PushTEnv, BlockDoesNotMoveWithoutContact) {
  PushTEnv env;
  env.Reset(FarApart());
  const PushTState before = env.State();
  EXPECT_FALSE(env.BlockTouched());
  for (int step = 0; step < 30; ++step) {
    env.Step(Eigen::Vector2d(60 + step, 100));
    EXPECT_FALSE(env.BlockTouched());
  }
  EXPECT_EQ(env.State().tail<3>(), before.tail<3>());  // bit for bit: nothing acted on it
}

TEST(PushTEnv, PushingMovesTheBlockOnlyThroughContact) {
  PushTEnv env;
  PushTState s;
  s << 256, 200, 256, 300, 0;  // pusher below the bar (the bar spans y in [300, 330])
  env.Reset(s);
  bool touched = false;
  for (int step = 0; step < 15; ++step) {
    env.Step(Eigen::Vector2d(256, 330));
    touched = touched || env.BlockTouched();
  }
  EXPECT_TRUE(touched);
  const PushTState after = env.State();
  EXPECT_GT(after(3), 300 + 1.0);  // pushed up
  // The disk never sinks into the bar by more than Chipmunk's collision slop and a step's motion.
  EXPECT_LT(after(1) + PushTEnv::kPusherRadius, after(3) + 1.0);
}

TEST(PushTEnv, SettingAStateSetsTheAngleBeforeThePosition) {
  // Chipmunk turns a body about its centre of gravity (0, 45), so the reference sets the angle
  // first: the position is then the body origin asked for, whatever the angle.
  PushTEnv env;
  env.Reset(FarApart());
  const PushTState got = env.State();
  EXPECT_NEAR((got - FarApart()).norm(), 0, 1e-9);
}

TEST(PushTEnv, CoverageIsOneAtTheGoalAndZeroFarFromIt) {
  PushTEnv env;
  PushTState s;
  s << 60, 60, PushTEnv::kGoalX, PushTEnv::kGoalY, PushTEnv::kGoalAngle;
  env.Reset(s);
  EXPECT_NEAR(env.Coverage(), 1.0, 1e-12);
  EXPECT_TRUE(env.Success());
  EXPECT_DOUBLE_EQ(env.Reward(), 1.0);
  s << 60, 60, 420, 420, 0;
  env.Reset(s);
  EXPECT_EQ(env.Coverage(), 0.0);
  EXPECT_FALSE(env.Success());
}

TEST(Coverage, OfAShiftedTeeIsTheBarOverlapOverTheArea) {
  // The T at the origin and the same T shifted 30 px along the bar: only the bars overlap,
  // (120 - 30) x 30 = 2700 of the T's 120 x 30 + 30 x 90 = 6300.
  auto tee = [](double dx) {
    Quad bar, stem;
    bar << -60 + dx, 30, 60 + dx, 30, 60 + dx, 0, -60 + dx, 0;
    stem << -15 + dx, 30, -15 + dx, 120, 15 + dx, 120, 15 + dx, 30;
    return std::vector<Quad>{bar, stem};
  };
  EXPECT_NEAR(CoverageOf(tee(30), tee(0)), 2700.0 / 6300.0, 1e-12);
  EXPECT_NEAR(CoverageOf(tee(0), tee(0)), 1.0, 1e-12);
  EXPECT_EQ(CoverageOf(tee(400), tee(0)), 0.0);
}

TEST(PushTEnv, TheTeeScalesWithBlockScale) {
  PushTOptions options;
  options.block_scale = 1.5;
  PushTEnv env(options);
  env.Reset(FarApart());
  const auto polygons = env.BlockPolygons();
  ASSERT_EQ(polygons.size(), 2u);
  // The bar's long side is 4 x 30 x 1.5 = 180 px.
  EXPECT_NEAR((polygons[0].row(0) - polygons[0].row(1)).norm() +
                  (polygons[0].row(1) - polygons[0].row(2)).norm(),
              180 + 45, 1e-9);
}

TEST(PushTEnv, MassAndMomentScaledTogetherLeaveThePathUnchanged) {
  // Against the kinematic pusher only the ratio of moment to mass matters (see PushTOptions).
  auto push = [](const PushTOptions& options) {
    PushTEnv env(options);
    PushTState s;
    s << 200, 200, 256, 300, 0.2;
    env.Reset(s);
    for (int step = 0; step < 25; ++step) env.Step(Eigen::Vector2d(300, 340));
    return env.State();
  };
  PushTOptions heavy, stiff;
  heavy.mass_scale = 3.0;
  stiff.moment_scale = 3.0;
  const PushTState reference = push({});
  EXPECT_NEAR((push(heavy) - reference).norm(), 0, 1e-6);
  EXPECT_GT((push(stiff) - reference).norm(), 1e-3);
}

TEST(PushTOptions, RejectsUnusableValues) {
  std::string why;
  EXPECT_TRUE(PushTOptions{}.IsValid(&why));
  PushTOptions o;
  o.block_scale = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("block_scale"), std::string::npos);
  o = {};
  o.k_p = std::nan("");
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("k_p"), std::string::npos);
  o = {};
  o.substeps = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THROW(PushTEnv{o}, std::invalid_argument);
}

TEST(AngleDifference, WrapsIntoMinusPiToPi) {
  EXPECT_NEAR(AngleDifference(2 * std::numbers::pi + 0.1, 0.0), 0.1, 1e-15);
  EXPECT_NEAR(AngleDifference(-0.1, 4 * std::numbers::pi), -0.1, 1e-14);
  EXPECT_NEAR(std::abs(AngleDifference(std::numbers::pi, 0)), std::numbers::pi, 1e-15);
}

// The reference draws its reset state with numpy's legacy RandomState; ResetState reproduces the
// draws bit for bit. Checked against numpy itself where PCID_PYTHON has it.
TEST(ResetState, EqualsNumpysLegacyRandomStateDraws) {
  const std::string python = PCID_PYTHON;
  if (!std::filesystem::exists(python)) GTEST_SKIP() << python << " not found; skipping";
  const std::string script =
      "import sys\n"
      "try:\n"
      "    import numpy as np\n"
      "except ImportError:\n"
      "    sys.exit(77)\n"
      "for seed in (0, 1, 7, 42, 1000, 4294967295):\n"
      "    rs = np.random.RandomState(seed=seed)\n"
      "    s = [rs.randint(50, 450), rs.randint(50, 450), rs.randint(100, 400),\n"
      "         rs.randint(100, 400), rs.randn() * 2 * np.pi - np.pi]\n"
      "    print(seed, *(float(v).hex() for v in s))\n";
  const std::string path = std::filesystem::temp_directory_path() / "pcid_reset_state.py";
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fputs(script.c_str(), f);
  std::fclose(f);
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> pipe(popen((python + " " + path).c_str(), "r"),
                                                       pclose);
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe.get())) out += buf;
  const int status = pclose(pipe.release());
  if (WIFEXITED(status) && WEXITSTATUS(status) == 77) GTEST_SKIP() << "no numpy; skipping";
  ASSERT_EQ(status, 0);
  std::istringstream lines(out);
  int checked = 0;
  for (std::string line; std::getline(lines, line); ++checked) {
    std::istringstream fields(line);
    std::uint64_t seed = 0;
    fields >> seed;
    const PushTState mine = ResetState(std::uint32_t(seed));
    for (int i = 0; i < 5; ++i) {
      std::string hex;
      fields >> hex;
      EXPECT_EQ(mine(i), std::strtod(hex.c_str(), nullptr)) << "seed " << seed << " field " << i;
    }
  }
  EXPECT_EQ(checked, 6);
}

}  // namespace
}  // namespace pcid::physics
