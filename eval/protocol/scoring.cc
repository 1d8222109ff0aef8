#include "eval/protocol/scoring.h"

#include <atomic>
#include <limits>
#include <mutex>

#include "db/schema.h"
#include "eval/protocol/interrupt.h"
#include "eval/protocol/parallel.h"
#include "stats/metrics.h"

namespace pcid::eval {
namespace {
constexpr std::int64_t kChunk = 256;
}  // namespace

std::vector<WindowScores> ScoreWindows(const std::shared_ptr<const ModelSet>& models,
                                       const std::vector<PendingWindow>& windows, int threads,
                                       const ProgressFn& progress, std::vector<double>& e_sr) {
  const auto total = static_cast<std::int64_t>(windows.size());
  const std::size_t K = static_cast<std::size_t>(models->shape.horizon);
  // Where each spread-calibration window's e^sr values go.
  std::vector<std::int64_t> e_sr_slot(windows.size(), -1);
  std::int64_t n_spread = 0;
  for (std::size_t i = 0; i < windows.size(); ++i) {
    if (windows[i].role == db::role::kSpreadCalibration) e_sr_slot[i] = n_spread++;
  }
  e_sr.assign(static_cast<std::size_t>(n_spread) * K, 0.0);
  std::vector<WindowScores> scores(windows.size());
  std::atomic<std::int64_t> scored{0};
  std::mutex progress_mutex;  // progress lines come from worker threads
  ParallelFor((total + kChunk - 1) / kChunk, threads, [&](std::int64_t c) {
    ThrowIfInterrupted();
    ChannelScorer scorer(models);
    const std::int64_t end = std::min(total, (c + 1) * kChunk);
    for (std::int64_t i = c * kChunk; i < end; ++i) {
      const auto n = static_cast<std::size_t>(i);
      scores[n] = scorer.ScoreBase(windows[n].window);
      if (e_sr_slot[n] >= 0) {
        for (std::size_t t = 0; t < K; ++t) {
          e_sr[static_cast<std::size_t>(e_sr_slot[n]) * K + t] = scorer.e_sr()[Eigen::Index(t)];
        }
      }
    }
    if (!progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);  // count and report in order
    progress("score windows", scored += end - c * kChunk, total);
  });
  return scores;
}

std::int64_t ThresholdIndex(std::int64_t b, double level) {
  // Guard the ceiling against representation error (0.95 * 599 = 569.05 exactly in decimal).
  const double x = level * static_cast<double>(b - 1);
  auto k = static_cast<std::int64_t>(std::ceil(x - 1e-9 * std::max(1.0, x)));
  return std::min<std::int64_t>(b, 1 + k);
}

Calibration Calibrate(const RunOptions& o, const ModelSet& models,
                      const std::vector<PendingWindow>& windows, const std::vector<double>& e_sr,
                      std::vector<WindowScores>& scores) {
  Calibration c;
  c.c_sr = o.channels.spread_margin * stats::QuantileLinear(e_sr, o.channels.spread_quantile) +
           o.scores.epsilon;
  for (WindowScores& s : scores) SetSpreadReference(c.c_sr, s);
  c.B = o.protocol.calibration_windows;
  c.k = ThresholdIndex(c.B, o.trigger.level);
  for (ChannelId ch : ActiveChannels(models)) {
    if (ch == ChannelId::kTrigger) continue;
    std::vector<double> cal;
    for (std::size_t i = 0; i < windows.size(); ++i) {
      if (windows[i].role == db::role::kCalibration) cal.push_back(scores[i][ch]);
    }
    c.tau[ch] = stats::OrderStatistic(cal, static_cast<std::size_t>(c.k));
  }
  const ChannelId trigger = *ChannelByName(models.trigger_score);
  for (WindowScores& s : scores) SetTrigger(trigger, c.tau.at(trigger), s);
  return c;
}

std::vector<RolloutErrors> EvaluateRollouts(const std::shared_ptr<const ModelSet>& models,
                                            const std::vector<RolloutWindow>& windows,
                                            int threads) {
  std::vector<RolloutErrors> errors(windows.size());
  const auto n = static_cast<std::int64_t>(windows.size());
  ParallelFor((n + kChunk - 1) / kChunk, threads, [&](std::int64_t c) {
    RolloutEvaluator ev(models);
    for (std::int64_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
      errors[std::size_t(i)] = ev.Evaluate(windows[std::size_t(i)]);
    }
  });
  return errors;
}

}  // namespace pcid::eval
