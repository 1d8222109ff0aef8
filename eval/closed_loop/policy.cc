#include "eval/closed_loop/policy.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pcid::eval {
namespace {

// The standard deviation of columns [first, first + 2) pooled over both.
double PooledStd(const std::vector<Episode>& episodes, int first) {
  double sum = 0, sum_sq = 0;
  std::int64_t n = 0;
  for (const Episode& e : episodes) {
    const auto block = e.z.middleCols(first, 2).array();
    sum += block.sum();
    sum_sq += block.square().sum();
    n += 2 * e.z.rows();
  }
  const double mean = sum / static_cast<double>(n);
  return std::sqrt(std::max(sum_sq / static_cast<double>(n) - mean * mean, 1e-12));
}

}  // namespace

Episode MirrorAcrossGoalAxis(const Episode& e) {
  if (e.z.cols() != 5 || e.a.cols() != 2) {
    throw std::invalid_argument("mirroring needs PushT's full state (5 columns) and 2-d commands");
  }
  // The axis through c = (256, 256) along the goal T's stem, u = (cos phi, sin phi) with
  // phi = 3 pi / 4: a point goes to c + R (p - c), R = 2 u u^T - I; an angle to pi / 2 - theta
  // (the body's y axis reflected, its x axis reflected and negated: the T is symmetric in x).
  const Eigen::RowVector2d c(256.0, 256.0);
  const Eigen::Vector2d u(-std::sqrt(0.5), std::sqrt(0.5));
  const Eigen::Matrix2d R = 2.0 * u * u.transpose() - Eigen::Matrix2d::Identity();
  const auto reflect = [&](Eigen::MatrixXd& m, int col) {
    const Eigen::MatrixXd centred = m.middleCols(col, 2).rowwise() - c;
    m.middleCols(col, 2) = (centred * R.transpose()).rowwise() + c;
  };
  Episode out = e;
  reflect(out.z, 0);
  reflect(out.z, 2);
  out.z.col(4) = (M_PI / 2.0 - e.z.col(4).array()).matrix();
  reflect(out.a, 0);
  return out;
}

std::vector<Episode> PolicyDemonstrations(const std::vector<Episode>& demonstrations, bool mirrored,
                                          const std::string& policy, std::int64_t* frames) {
  std::vector<Episode> train = demonstrations;
  if (mirrored) {
    for (const Episode& e : demonstrations) train.push_back(MirrorAcrossGoalAxis(e));
  }
  *frames = 0;
  for (const Episode& e : train) {
    if (e.z.cols() != 5 || e.a.cols() != 2) {
      throw std::invalid_argument(policy +
                                  " needs PushT's full state (5 columns) and 2-d commands");
    }
    *frames += e.frames();
  }
  if (*frames == 0) throw std::invalid_argument(policy + " needs train frames");
  return train;
}

NearestChunkPolicy::NearestChunkPolicy(const std::vector<Episode>& demonstrations, int chunk,
                                       bool mirrored)
    : chunk_(chunk) {
  if (chunk < 1) throw std::invalid_argument("policy chunk must be >= 1");
  std::int64_t frames = 0;
  const std::vector<Episode> train =
      PolicyDemonstrations(demonstrations, mirrored, "the nearest-chunk policy", &frames);
  pusher_scale_ = PooledStd(train, 0);
  block_scale_ = PooledStd(train, 2);
  features_.resize(frames, 6);
  chunks_.reserve(static_cast<std::size_t>(frames));
  Eigen::Index row = 0;
  for (const Episode& e : train) {
    for (Eigen::Index t = 0; t < e.frames(); ++t, ++row) {
      features_.row(row) = Features(e.z.row(t).transpose());
      Eigen::MatrixXd offsets(chunk, 2);
      for (int k = 0; k < chunk; ++k) {
        const Eigen::Index s = std::min<Eigen::Index>(t + k, e.frames() - 1);
        offsets.row(k) = e.a.row(s) - e.z.row(t).head<2>();
      }
      chunks_.push_back(std::move(offsets));
    }
  }
}

Eigen::RowVectorXd NearestChunkPolicy::Features(const Eigen::Ref<const Eigen::VectorXd>& z) const {
  Eigen::RowVectorXd f(6);
  f << z(0) / pusher_scale_, z(1) / pusher_scale_, z(2) / block_scale_, z(3) / block_scale_,
      std::cos(z(4)), std::sin(z(4));
  return f;
}

Eigen::MatrixXd NearestChunkPolicy::Propose(
    const Eigen::Ref<const Eigen::VectorXd>& observed) const {
  if (observed.size() != 5) throw std::invalid_argument("the policy observes 5 numbers");
  const Eigen::RowVectorXd q = Features(observed);
  Eigen::Index nearest = 0;  // the first of equally near frames
  (features_.rowwise() - q).rowwise().squaredNorm().minCoeff(&nearest);
  return chunks_[static_cast<std::size_t>(nearest)].rowwise() + observed.head<2>().transpose();
}

PolicyProposal NearestChunkPolicy::ProposeChunk(
    const Eigen::Ref<const Eigen::MatrixXd>& history) const {
  if (history.rows() < 1) throw std::invalid_argument("the policy needs an observation");
  return {Propose(history.bottomRows(1).transpose()), std::nullopt, {}};
}

}  // namespace pcid::eval
