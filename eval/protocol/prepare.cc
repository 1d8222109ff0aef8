#include "eval/protocol/prepare.h"

#include <cmath>
#include <stdexcept>

#include "db/schema.h"
#include "stats/metrics.h"
#include "stats/random.h"

namespace pcid::eval {
namespace {

// Episode indices in split order: a seeded Fisher-Yates permutation, or the stored order.
std::vector<std::size_t> SplitOrder(std::size_t n, const RunOptions& o) {
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  if (o.split.order == "shuffle") {
    stats::Rng rng(stats::DeriveSeed(o.seed, {stats::Tag("split")}));
    for (std::size_t i = n; i > 1; --i) {
      const auto k = static_cast<std::size_t>(rng.UniformInt(0, static_cast<std::int64_t>(i) - 1));
      std::swap(order[i - 1], order[k]);
    }
  }
  return order;
}

double ScaleOf(std::vector<double> v, const ScaleOptions& o) {
  return o.margin * stats::QuantileLinear(std::move(v), o.quantile) + o.epsilon;
}

}  // namespace

Standardizer FitStandardizer(std::span<const Episode* const> train, double epsilon) {
  if (train.empty()) throw std::invalid_argument("FitStandardizer: no training frames");
  const Eigen::Index dz = train.front()->z.cols(), da = train.front()->a.cols();
  Standardizer s;
  s.epsilon = epsilon;
  std::int64_t n = 0;
  Eigen::RowVectorXd z_sum = Eigen::RowVectorXd::Zero(dz), a_sum = Eigen::RowVectorXd::Zero(da);
  for (const Episode* e : train) {
    z_sum += e->z.colwise().sum();
    a_sum += e->a.colwise().sum();
    n += e->frames();
  }
  if (n == 0) throw std::invalid_argument("FitStandardizer: no training frames");
  s.z_mean = z_sum / static_cast<double>(n);
  s.a_mean = a_sum / static_cast<double>(n);
  // Second pass for the centred sums of squares (numerically safer than E[x^2] - E[x]^2).
  Eigen::RowVectorXd z_ss = Eigen::RowVectorXd::Zero(dz), a_ss = Eigen::RowVectorXd::Zero(da);
  for (const Episode* e : train) {
    z_ss += (e->z.rowwise() - s.z_mean).array().square().colwise().sum().matrix();
    a_ss += (e->a.rowwise() - s.a_mean).array().square().colwise().sum().matrix();
  }
  s.z_std = (z_ss / static_cast<double>(n)).cwiseSqrt();
  s.a_std = (a_ss / static_cast<double>(n)).cwiseSqrt();
  return s;
}

ReferenceScales FitReferenceScales(std::span<const Episode* const> train, const ScaleOptions& o) {
  ReferenceScales s;
  std::vector<double> v;
  for (int p = 1; p <= 3; ++p) {
    v.clear();
    for (const Episode* e : train) AppendDifferenceNorms(e->z, p, v);
    s.cz[static_cast<std::size_t>(p - 1)] = ScaleOf(v, o);
  }
  for (int p = 1; p <= 2; ++p) {
    v.clear();
    for (const Episode* e : train) AppendDifferenceNorms(e->a, p, v);
    s.ca[static_cast<std::size_t>(p - 1)] = ScaleOf(v, o);
  }
  s.eta = o.pair_eta * s.cz[0];
  return s;
}

PreparedData PrepareData(const Dataset& data, const RunOptions& o) {
  PreparedData p;
  p.shape = {data.state_dim, data.command_dim, o.protocol.horizon, o.history_length};
  const std::size_t n = data.episodes.size();
  const std::vector<std::size_t> order = SplitOrder(n, o);
  const auto n_train = static_cast<std::size_t>(std::floor(o.split.train * double(n)));
  const auto n_cal = static_cast<std::size_t>(std::floor(o.split.calibration * double(n)));
  if (n_train == 0 || n_cal == 0 || n_train + n_cal >= n) {
    throw std::runtime_error("only " + std::to_string(n) + " episodes with at least " +
                             std::to_string(p.shape.states()) +
                             " frames: too few for a train, calibration and test split");
  }
  p.split.assign(n, "");
  for (std::size_t r = 0; r < n; ++r) {
    p.split[order[r]] = std::string(r < n_train           ? db::split::kTrain
                                    : r < n_train + n_cal ? db::split::kCalibration
                                                          : db::split::kTest);
  }
  std::vector<const Episode*> raw_train;
  for (std::size_t i = 0; i < n; ++i) {
    if (p.split[i] == db::split::kTrain) raw_train.push_back(&data.episodes[i]);
  }
  p.standardizer = FitStandardizer(raw_train, o.scores.epsilon);
  p.standardized.reserve(n);
  for (const Episode& e : data.episodes) {
    p.standardized.push_back(
        {e.id, p.standardizer.StandardizeStates(e.z), p.standardizer.StandardizeCommands(e.a)});
  }
  // Pools list episodes in permutation order, so "index" and "shuffle" differ only in the split.
  for (std::size_t r = 0; r < n; ++r) {
    const std::size_t i = order[r];
    const Episode* e = &p.standardized[i];
    (p.split[i] == db::split::kTrain         ? p.train
     : p.split[i] == db::split::kCalibration ? p.calibration
                                             : p.test)
        .push_back(e);
  }
  p.scales = FitReferenceScales(p.train, o.scores);
  return p;
}

}  // namespace pcid::eval
