#include "eval/physics/pusht.h"

#include <chipmunk/chipmunk.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <numbers>
#include <random>
#include <stdexcept>

#include "eval/physics/coverage.h"

namespace pcid::physics {
namespace {

// The reference's T at scale 30 * block_scale, in body coordinates: the bar, then the stem; with
// Sentinel's x and y scales, its thickness scaled by y and its length by x.
using Box = std::array<cpVect, 4>;
std::array<Box, 2> TeeBoxes(const PushTOptions& o) {
  const double scale = 30.0 * o.block_scale * o.block_scale_y;
  const double length = 4.0 * o.block_scale_x / o.block_scale_y;
  const Box bar = {cpv(-length * scale / 2, scale), cpv(length * scale / 2, scale),
                   cpv(length * scale / 2, 0), cpv(-length * scale / 2, 0)};
  const Box stem = {cpv(-scale / 2, scale), cpv(-scale / 2, length * scale),
                    cpv(scale / 2, length * scale), cpv(scale / 2, scale)};
  return {bar, stem};
}

// The T's polygons in the world, each body-frame vertex mapped by `to_world`.
template <typename ToWorld>
std::vector<Quad> PlacePolygons(const std::array<Box, 2>& boxes, ToWorld to_world) {
  std::vector<Quad> out;
  for (const Box& box : boxes) {
    Quad p;
    for (int i = 0; i < 4; ++i) {
      const cpVect w = to_world(box[std::size_t(i)]);
      p.row(i) << w.x, w.y;
    }
    out.push_back(p);
  }
  return out;
}

// numpy's legacy RandomState for an integer seed: MT19937 seeded by init_genrand (as
// std::mt19937 is), randint by masked rejection, randn by the polar method (second value first).
class LegacyRandomState {
 public:
  explicit LegacyRandomState(std::uint32_t seed) : mt_(seed) {}
  // randint(low, high): an integer in [low, high).
  double RandInt(std::int64_t low, std::int64_t high) {
    const std::uint32_t range = std::uint32_t(high - 1 - low);
    std::uint32_t mask = range;
    for (int shift : {1, 2, 4, 8, 16}) mask |= mask >> shift;
    std::uint32_t v = 0;
    do v = std::uint32_t(mt_()) & mask;
    while (v > range);
    return double(low + std::int64_t(v));
  }
  double RandN() {
    double x1 = 0, x2 = 0, r2 = 0;
    do {
      x1 = 2.0 * Double() - 1.0;
      x2 = 2.0 * Double() - 1.0;
      r2 = x1 * x1 + x2 * x2;
    } while (r2 >= 1.0 || r2 == 0.0);
    return std::sqrt(-2.0 * std::log(r2) / r2) * x2;
  }

 private:
  double Double() {  // genrand_res53
    const std::int32_t a = std::int32_t(std::uint32_t(mt_()) >> 5);
    const std::int32_t b = std::int32_t(std::uint32_t(mt_()) >> 6);
    return (a * 67108864.0 + b) / 9007199254740992.0;
  }
  std::mt19937 mt_;
};

// Debian's libchipmunk is built with its debug checks on, and its first cpSpaceNew prints two
// lines to standard output, which would land in the middle of pcid's own output (`pcid dump`, a
// CSV on stdout). The first space is therefore made once with standard output sent to
// /dev/null; Chipmunk prints nothing after that.
void SilenceChipmunkBanner() {
  static std::once_flag once;
  std::call_once(once, [] {
    std::fflush(stdout);
    const int saved = dup(STDOUT_FILENO);
    const int null = open("/dev/null", O_WRONLY);
    if (saved < 0 || null < 0) {
      if (saved >= 0) close(saved);
      if (null >= 0) close(null);
      return;
    }
    dup2(null, STDOUT_FILENO);
    cpSpaceFree(cpSpaceNew());
    std::fflush(stdout);
    dup2(saved, STDOUT_FILENO);
    close(saved);
    close(null);
  });
}

}  // namespace

// The Chipmunk objects of one table. Chipmunk frees no body or shape with its space.
struct PushTEnv::Table {
  cpSpace* space = nullptr;
  cpBody* pusher = nullptr;
  cpBody* block = nullptr;
  std::vector<cpShape*> shapes;
  std::array<Box, 2> boxes{};

  explicit Table(const PushTOptions& options) {
    SilenceChipmunkBanner();
    space = cpSpaceNew();
    cpSpaceSetGravity(space, cpv(0, 0));
    cpSpaceSetDamping(space, 0);
    AddWalls();
    AddPusher();
    AddBlock(options);
  }
  ~Table() {
    for (cpShape* shape : shapes) {
      cpSpaceRemoveShape(space, shape);
      cpShapeFree(shape);
    }
    for (cpBody* body : {pusher, block}) {
      cpSpaceRemoveBody(space, body);
      cpBodyFree(body);
    }
    cpSpaceFree(space);
  }
  Table(const Table&) = delete;
  Table& operator=(const Table&) = delete;

  void AddWalls() {
    const cpVect ends[4][2] = {{cpv(5, 506), cpv(5, 5)},
                               {cpv(5, 5), cpv(506, 5)},
                               {cpv(506, 5), cpv(506, 506)},
                               {cpv(5, 506), cpv(506, 506)}};
    for (const auto& e : ends) {
      shapes.push_back(
          cpSpaceAddShape(space, cpSegmentShapeNew(cpSpaceGetStaticBody(space), e[0], e[1], 2)));
    }
  }
  void AddPusher() {
    pusher = cpSpaceAddBody(space, cpBodyNewKinematic());
    cpBodySetPosition(pusher, cpv(256, 400));
    shapes.push_back(
        cpSpaceAddShape(space, cpCircleShapeNew(pusher, PushTEnv::kPusherRadius, cpv(0, 0))));
  }
  void AddBlock(const PushTOptions& options) {
    boxes = TeeBoxes(options);
    const double mass = 1.0 * options.mass_scale;
    // The reference's quirk: both inertias from the bar's vertices.
    const double bar_moment = cpMomentForPoly(mass, 4, boxes[0].data(), cpv(0, 0), 0);
    block = cpBodyNew(mass, (bar_moment + bar_moment) * options.moment_scale);
    cpShape* bar = cpPolyShapeNew(block, 4, boxes[0].data(), cpTransformIdentity, 0);
    cpShape* stem = cpPolyShapeNew(block, 4, boxes[1].data(), cpTransformIdentity, 0);
    cpBodySetCenterOfGravity(
        block,
        cpvmult(cpvadd(cpShapeGetCenterOfGravity(bar), cpShapeGetCenterOfGravity(stem)), 0.5));
    cpBodySetPosition(block, cpv(256, 300));
    cpBodySetAngle(block, 0);
    cpSpaceAddBody(space, block);
    shapes.push_back(cpSpaceAddShape(space, bar));
    shapes.push_back(cpSpaceAddShape(space, stem));
  }
};

bool PushTOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(block_scale) || block_scale > 4) {
    return fail("physics.block_scale must be in (0, 4]");
  }
  if (!positive(block_scale_x) || block_scale_x > 4 || !positive(block_scale_y) ||
      block_scale_y > 4) {
    return fail("the block's x and y scales must be in (0, 4]");
  }
  if (!positive(mass_scale)) return fail("physics.mass_scale must be finite and > 0");
  if (!positive(moment_scale)) return fail("physics.moment_scale must be finite and > 0");
  if (!std::isfinite(k_p) || k_p < 0) return fail("physics.k_p must be finite and >= 0");
  if (!std::isfinite(k_v) || k_v < 0) return fail("physics.k_v must be finite and >= 0");
  if (substeps < 1 || substeps > 1000) return fail("physics.substeps must be in [1, 1000]");
  if (!positive(substep_seconds)) return fail("physics.substep_seconds must be finite and > 0");
  return true;
}

PushTEnv::PushTEnv(const PushTOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  table_ = std::make_unique<Table>(options_);
}
PushTEnv::~PushTEnv() = default;
PushTEnv::PushTEnv(PushTEnv&&) noexcept = default;
PushTEnv& PushTEnv::operator=(PushTEnv&&) noexcept = default;

PushTState ResetState(std::uint32_t seed) {
  LegacyRandomState rs(seed);
  PushTState s;
  s(0) = rs.RandInt(50, 450);
  s(1) = rs.RandInt(50, 450);
  s(2) = rs.RandInt(100, 400);
  s(3) = rs.RandInt(100, 400);
  s(4) = rs.RandN() * 2 * std::numbers::pi - std::numbers::pi;
  return s;
}

PushTState PushTEnv::Reset(std::uint32_t seed) {
  Reset(ResetState(seed));
  return State();
}

void PushTEnv::Reset(const PushTState& state) {
  table_.reset();
  table_ = std::make_unique<Table>(options_);
  SetState(state);
}

void PushTEnv::PlacePose(const PushTState& state) {
  cpBodySetPosition(table_->pusher, cpv(state(0), state(1)));
  cpBodySetAngle(table_->block, state(4));
  cpBodySetPosition(table_->block, cpv(state(2), state(3)));
}

void PushTEnv::ResetLegacy(const PushTState& state) {
  table_.reset();
  table_ = std::make_unique<Table>(options_);
  cpBodySetPosition(table_->pusher, cpv(state(0), state(1)));
  cpBodySetPosition(table_->block, cpv(state(2), state(3)));
  cpBodySetAngle(table_->block, state(4));
  block_touched_ = false;
  cpSpaceStep(table_->space, options_.substep_seconds);
  cpBodyEachArbiter(
      table_->block, [](cpBody*, cpArbiter*, void* flag) { *static_cast<bool*>(flag) = true; },
      &block_touched_);
}

void PushTEnv::SetState(const PushTState& state) {
  PlacePose(state);
  block_touched_ = false;
  cpSpaceStep(table_->space, options_.substep_seconds);
  cpBodyEachArbiter(
      table_->block, [](cpBody*, cpArbiter*, void* flag) { *static_cast<bool*>(flag) = true; },
      &block_touched_);
}

void PushTEnv::Substep(const Eigen::Vector2d& goal) {
  const cpVect p = cpBodyGetPosition(table_->pusher);
  const cpVect v = cpBodyGetVelocity(table_->pusher);
  const double dt = options_.substep_seconds;
  // The reference's arithmetic, operation for operation: a = k_p (g - p) + k_v (0 - v), v += a dt.
  const double ax = options_.k_p * (goal(0) - p.x) + options_.k_v * (0.0 - v.x);
  const double ay = options_.k_p * (goal(1) - p.y) + options_.k_v * (0.0 - v.y);
  cpBodySetVelocity(table_->pusher, cpv(v.x + ax * dt, v.y + ay * dt));
  cpSpaceStep(table_->space, dt);
  cpBodyEachArbiter(
      table_->block, [](cpBody*, cpArbiter*, void* flag) { *static_cast<bool*>(flag) = true; },
      &block_touched_);
}

void PushTEnv::SetGains(double k_p, double k_v) {
  if (!(std::isfinite(k_p) && k_p > 0 && std::isfinite(k_v) && k_v > 0)) {
    throw std::invalid_argument("PushT gains must be finite and > 0");
  }
  options_.k_p = k_p;
  options_.k_v = k_v;
}

void PushTEnv::Step(const Eigen::Vector2d& goal) {
  block_touched_ = false;
  for (int i = 0; i < options_.substeps; ++i) Substep(goal);
}

PushTState PushTEnv::State() const {
  const cpVect p = cpBodyGetPosition(table_->pusher);
  const cpVect b = cpBodyGetPosition(table_->block);
  PushTState s;
  s << p.x, p.y, b.x, b.y, cpBodyGetAngle(table_->block);
  return s;
}

Eigen::Vector2d PushTEnv::PusherVelocity() const {
  const cpVect v = cpBodyGetVelocity(table_->pusher);
  return {v.x, v.y};
}

void PushTEnv::SetPusherVelocity(const Eigen::Vector2d& velocity) {
  cpBodySetVelocity(table_->pusher, cpv(velocity(0), velocity(1)));
}

std::vector<Quad> PushTEnv::BlockPolygons() const {
  const cpBody* block = table_->block;
  return PlacePolygons(table_->boxes, [block](cpVect v) { return cpBodyLocalToWorld(block, v); });
}

std::vector<Quad> PushTEnv::GoalPolygons() const {
  // The reference's goal body: position, then angle, centre of gravity at its origin.
  const cpTransform t = cpTransformRigid(cpv(kGoalX, kGoalY), kGoalAngle);
  return PlacePolygons(table_->boxes, [&t](cpVect v) { return cpTransformPoint(t, v); });
}

double PushTEnv::Coverage() const { return CoverageOf(BlockPolygons(), GoalPolygons()); }

double PushTEnv::Reward() const { return std::clamp(Coverage() / kSuccessCoverage, 0.0, 1.0); }

double AngleDifference(double a, double b) { return std::remainder(a - b, 2 * std::numbers::pi); }

}  // namespace pcid::physics
