#include "eval/closed_loop/decision_channels.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pcid::eval {

double ActionSampleVariance(const std::vector<Eigen::MatrixXd>& samples) {
  const auto n = static_cast<Eigen::Index>(samples.size());
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  const Eigen::MatrixXd& first = samples.front();
  Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(first.rows(), first.cols());
  for (const Eigen::MatrixXd& s : samples) {
    if (s.rows() != first.rows() || s.cols() != first.cols()) {
      throw std::invalid_argument("a_var: the decision's samples differ in shape");
    }
    mean += s;
  }
  mean /= static_cast<double>(n);
  double sum = 0.0;
  for (const Eigen::MatrixXd& s : samples) sum += (s - mean).squaredNorm();
  return sum / static_cast<double>(n - 1) / static_cast<double>(first.rows());
}

double ChunkDiscrepancy(const Eigen::MatrixXd& commands, const ExecutedPredictions& before) {
  const Eigen::Index overlap = before.last_commands.rows() - before.last_executed;
  if (before.last_commands.rows() == 0 || overlap <= 0) return 0.0;
  const Eigen::Index n = std::min<Eigen::Index>(overlap, commands.rows());
  const double sum =
      (commands.topRows(n) - before.last_commands.middleRows(before.last_executed, n))
          .squaredNorm();
  return std::sqrt(sum / static_cast<double>(n));
}

void ScoreClosedLoopChannels(const Eigen::MatrixXd& commands,
                             const std::vector<Eigen::MatrixXd>& samples,
                             const ExecutedPredictions& before, int last_proposals,
                             WindowScores& scores) {
  scores[ChannelId::kAVar] = ActionSampleVariance(samples);
  scores[ChannelId::kDChunk] = ChunkDiscrepancy(commands, before);
  const std::size_t n = before.deviation.size();
  scores[ChannelId::kDLast] = n > 0 ? before.deviation.back() : 0.0;
  scores[ChannelId::kDLastPusher] = n > 0 ? before.pusher_deviation.back() : 0.0;
  // The last m' of d_last's values, this proposal's included: d_last of proposal j is the
  // deviation of proposal j - 1, and 0 for j = 0.
  const std::size_t m = std::min<std::size_t>(static_cast<std::size_t>(last_proposals), n + 1);
  double sum = 0.0;
  for (std::size_t j = n + 1 - m; j <= n; ++j) sum += j > 0 ? before.deviation[j - 1] : 0.0;
  scores[ChannelId::kDLastMean] = sum / static_cast<double>(m);
}

}  // namespace pcid::eval
