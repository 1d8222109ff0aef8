#include "eval/data/simulator.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "eval/data/sha256.h"
#include "stats/random.h"

namespace pcid::eval {
namespace {

using stats::DeriveSeed;
using stats::Rng;
using stats::Tag;

// One control period of the PD law under goal a: substeps of
//   v <- v + (k_p (a - x) - k_v v) dt,   x <- x + v dt,   dt = 1 / (control_hz substeps).
void Step(const SimulatorOptions& o, const Eigen::VectorXd& kp, const Eigen::VectorXd& kv,
          const Eigen::VectorXd& a, Eigen::VectorXd& x, Eigen::VectorXd& v) {
  const double dt = 1.0 / (o.control_hz * o.substeps);
  for (int s = 0; s < o.substeps; ++s) {
    v += (kp.cwiseProduct(a - x) - kv.cwiseProduct(v)) * dt;
    x += v * dt;
  }
}

// Fills out with one draw per coordinate. Coordinates are drawn last to first: the order the
// 2-D simulator has always used, kept so that its data stay the same.
template <typename Draw>
void PerCoordinate(Eigen::VectorXd& out, Draw&& draw) {
  for (Eigen::Index c = out.size() - 1; c >= 0; --c) out[c] = draw(c);
}

}  // namespace

bool SimulatorOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (episodes < 1) return fail("simulator.episodes must be >= 1");
  if (min_frames < 2) return fail("simulator.min_frames must be >= 2");
  if (max_frames < min_frames) return fail("simulator.max_frames must be >= simulator.min_frames");
  if (dims < 1 || dims > 64) return fail("simulator.dims must lie in [1, 64]");
  if (!kp_per_coordinate.empty() && static_cast<int>(kp_per_coordinate.size()) != dims) {
    return fail("simulator.kp_per_coordinate needs one gain per coordinate (simulator.dims)");
  }
  if (!kv_per_coordinate.empty() && static_cast<int>(kv_per_coordinate.size()) != dims) {
    return fail("simulator.kv_per_coordinate needs one gain per coordinate (simulator.dims)");
  }
  for (int c = 0; c < dims; ++c) {
    if (!(Kp(c) > 0)) return fail("simulator.kp must be > 0");
    if (!(Kv(c) >= 0)) return fail("simulator.kv must be >= 0");
  }
  if (!(control_hz > 0)) return fail("simulator.control_hz must be > 0");
  if (substeps < 1) return fail("simulator.substeps must be >= 1");
  if (!(workspace > 2 * margin) || margin < 0) {
    return fail("simulator.workspace must exceed twice the margin");
  }
  if (!(waypoint_sigma >= 0)) return fail("simulator.waypoint_sigma must be >= 0");
  if (min_segment < 1) return fail("simulator.min_segment must be >= 1");
  if (max_segment < min_segment) {
    return fail("simulator.max_segment must be >= simulator.min_segment");
  }
  return true;
}

std::vector<Episode> SimulateEpisodes(const SimulatorOptions& o, std::uint64_t seed) {
  std::vector<Episode> out;
  out.reserve(static_cast<std::size_t>(o.episodes));
  const double lo = o.margin, hi = o.workspace - o.margin;
  auto clamp = [&](double x) { return std::clamp(x, lo, hi); };
  const int d = o.dims;
  Eigen::VectorXd kp(d), kv(d);
  for (int c = 0; c < d; ++c) {
    kp[c] = o.Kp(c);
    kv[c] = o.Kv(c);
  }
  Eigen::VectorXd from(d), to(d), x(d), v(d), goal(d);
  for (std::int64_t e = 0; e < o.episodes; ++e) {
    Rng rng(DeriveSeed(seed, {Tag("simulator"), static_cast<std::uint64_t>(e)}));
    const std::int64_t frames = rng.UniformInt(o.min_frames, o.max_frames);
    Episode ep;
    ep.id = e;
    ep.z.resize(frames, d);
    ep.a.resize(frames, d);
    // Goal path: cosine-eased segments between random-walk waypoints.
    PerCoordinate(from, [&](Eigen::Index) { return lo + (hi - lo) * rng.Uniform(); });
    PerCoordinate(x, [&](Eigen::Index c) { return clamp(from[c] + 20.0 * rng.Normal()); });
    v.setZero();
    to = from;
    std::int64_t seg_len = 0, seg_pos = 0;
    for (std::int64_t t = 0; t < frames; ++t) {
      if (seg_pos == seg_len) {
        from = to;
        PerCoordinate(
            to, [&](Eigen::Index c) { return clamp(from[c] + o.waypoint_sigma * rng.Normal()); });
        seg_len = rng.UniformInt(o.min_segment, o.max_segment);
        seg_pos = 0;
      }
      ++seg_pos;
      const double s = static_cast<double>(seg_pos) / static_cast<double>(seg_len);
      const double w = 0.5 - 0.5 * std::cos(std::numbers::pi * s);
      goal = ((1.0 - w) * from + w * to).cwiseMax(lo).cwiseMin(hi);
      ep.z.row(t) = x.transpose();
      ep.a.row(t) = goal.transpose();
      Step(o, kp, kv, goal, x, v);
    }
    out.push_back(std::move(ep));
  }
  return out;
}

Dataset SimulateDataset(const SimulatorOptions& options, std::uint64_t seed,
                        const LoadOptions& load) {
  std::vector<Episode> raw = SimulateEpisodes(options, seed);
  Sha256 hash;
  for (const Episode& e : raw) {
    const std::int64_t n = e.frames();
    hash.Update(&n, sizeof n);
    hash.Update(e.z.data(), sizeof(double) * static_cast<std::size_t>(e.z.size()));
    hash.Update(e.a.data(), sizeof(double) * static_cast<std::size_t>(e.a.size()));
  }
  Dataset out;
  out.source = "simulator:seed=" + std::to_string(seed);
  if (options.dims != 2) out.source += ":dims=" + std::to_string(options.dims);
  out.sha256 = hash.HexDigest();
  FinishDataset(std::move(raw), load, "simulator", out);
  return out;
}

}  // namespace pcid::eval
