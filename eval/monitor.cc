#include "eval/monitor.h"

#include <charconv>
#include <cmath>

namespace pcid::eval {

Monitor::Monitor(ModelSet models) : models_(std::move(models)), scorer_(models_) {}

MonitorResult Monitor::Score(const Proposal& p) {
  const Standardizer& s = models_.standardizer;
  window_.z =
      ((p.states.rowwise() - s.z_mean).array().rowwise() / (s.z_std.array() + s.epsilon)).matrix();
  window_.a = ((p.commands.rowwise() - s.a_mean).array().rowwise() / (s.a_std.array() + s.epsilon))
                  .matrix();
  MonitorResult r;
  r.scores = scorer_.Score(window_);
  r.trigger = r.scores.trigger > 0.5;
  return r;
}

std::optional<std::string> ParseProposalLine(std::string_view line, Proposal& out) {
  constexpr int kExpected = 2 * (kHorizon + 1) + 2 * kHorizon;
  int count = 0;
  std::size_t pos = 0;
  while (pos <= line.size()) {
    std::size_t comma = line.find(',', pos);
    if (comma == std::string_view::npos) comma = line.size();
    std::string_view f = line.substr(pos, comma - pos);
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t' || f.back() == '\r')) {
      f.remove_suffix(1);
    }
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    if (f.empty() || ec != std::errc() || ptr != f.data() + f.size()) {
      return "field " + std::to_string(count + 1) + " ('" + std::string(f.substr(0, 32)) +
             "') is not a number";
    }
    if (!std::isfinite(v)) return "field " + std::to_string(count + 1) + " is not finite";
    if (count < kExpected) {
      if (count < 2 * (kHorizon + 1)) {
        out.states(count / 2, count % 2) = v;
      } else {
        const int k = count - 2 * (kHorizon + 1);
        out.commands(k / 2, k % 2) = v;
      }
    }
    ++count;
    pos = comma + 1;
  }
  if (count != kExpected) {
    return "expected " + std::to_string(kExpected) +
           " numbers (33 positions then 32 goals, x and y each), got " + std::to_string(count);
  }
  return std::nullopt;
}

}  // namespace pcid::eval
