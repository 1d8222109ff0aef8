#include "eval/simulator.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "eval/random.h"
#include "eval/sha256.h"

namespace pcid::eval {

std::vector<Episode> SimulateEpisodes(const SimulatorOptions& o, std::uint64_t seed) {
  std::vector<Episode> out;
  out.reserve(static_cast<std::size_t>(o.episodes));
  const double lo = o.margin, hi = o.workspace - o.margin;
  auto clamp = [&](double x) { return std::clamp(x, lo, hi); };
  for (std::int64_t e = 0; e < o.episodes; ++e) {
    Rng rng(DeriveSeed(seed, {Tag("simulator"), static_cast<std::uint64_t>(e)}));
    const std::int64_t frames = rng.UniformInt(o.min_frames, o.max_frames);
    Episode ep;
    ep.id = e;
    ep.z.resize(frames, 2);
    ep.a.resize(frames, 2);
    // Goal path: cosine-eased segments between random-walk waypoints.
    Eigen::Vector2d from(lo + (hi - lo) * rng.Uniform(), lo + (hi - lo) * rng.Uniform());
    Eigen::Vector2d x(clamp(from.x() + 20.0 * rng.Normal()), clamp(from.y() + 20.0 * rng.Normal()));
    Eigen::Vector2d v = Eigen::Vector2d::Zero();
    Eigen::Vector2d to = from;
    std::int64_t seg_len = 0, seg_pos = 0;
    for (std::int64_t t = 0; t < frames; ++t) {
      if (seg_pos == seg_len) {
        from = to;
        to = Eigen::Vector2d(clamp(from.x() + o.waypoint_sigma * rng.Normal()),
                             clamp(from.y() + o.waypoint_sigma * rng.Normal()));
        seg_len = rng.UniformInt(o.min_segment, o.max_segment);
        seg_pos = 0;
      }
      ++seg_pos;
      const double s = static_cast<double>(seg_pos) / static_cast<double>(seg_len);
      const double w = 0.5 - 0.5 * std::cos(std::numbers::pi * s);
      const Eigen::Vector2d goal = ((1.0 - w) * from + w * to).cwiseMax(lo).cwiseMin(hi);
      ep.z.row(t) = x.transpose();
      ep.a.row(t) = goal.transpose();
      predictors::PdPlantStep<double>(o.kp, o.kv, o.plant, goal, x, v);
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
  out.sha256 = hash.HexDigest();
  FinishDataset(std::move(raw), load, "simulator", out);
  return out;
}

}  // namespace pcid::eval
