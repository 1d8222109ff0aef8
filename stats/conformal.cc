#include "stats/conformal.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pcid::stats {
namespace {

void CheckSeries(const std::vector<std::vector<double>>& all, const char* what) {
  for (const std::vector<double>& s : all) {
    if (s.empty()) throw std::invalid_argument(std::string("conformal band: an empty ") + what);
    for (double x : s) {
      if (!std::isfinite(x)) {
        throw std::invalid_argument(std::string("conformal band: a value of a ") + what +
                                    " that is not finite");
      }
    }
  }
}

// mu_t and s_t over the series reaching t, while at least two do; then carried on.
void FitMoments(const std::vector<std::vector<double>>& fit, ConformalBand& band) {
  std::size_t longest = 0;
  for (const auto& s : fit) longest = std::max(longest, s.size());
  for (std::size_t t = 0; t < longest; ++t) {
    double n = 0, sum = 0, sq = 0;
    for (const auto& s : fit) {
      if (t >= s.size()) continue;
      n += 1;
      sum += s[t];
    }
    if (n < 2) break;
    const double mean = sum / n;
    for (const auto& s : fit) {
      if (t < s.size()) sq += (s[t] - mean) * (s[t] - mean);
    }
    band.mean.push_back(mean);
    band.scale.push_back(std::sqrt(sq / (n - 1)));
  }
  const double top = *std::max_element(band.scale.begin(), band.scale.end());
  for (double& s : band.scale) s = std::max(s, 1e-9 + 1e-6 * top);
}

}  // namespace

double ConformalBand::Bound(std::size_t t) const {
  const std::size_t i = std::min(t, mean.size() - 1);
  return mean[i] + quantile * scale[i];
}

ConformalBand FitConformalBand(const std::vector<std::vector<double>>& fit,
                               const std::vector<std::vector<double>>& calibration, double alpha) {
  if (!(alpha > 0 && alpha < 1)) throw std::invalid_argument("conformal band: alpha in (0, 1)");
  if (fit.size() < 2 || calibration.empty()) {
    throw std::invalid_argument("conformal band: needs 2 fit series and 1 calibration series");
  }
  CheckSeries(fit, "fit series");
  CheckSeries(calibration, "calibration series");
  ConformalBand band;
  band.alpha = alpha;
  band.calibration_series = static_cast<int>(calibration.size());
  FitMoments(fit, band);
  std::vector<double> r;
  for (const auto& s : calibration) {
    double worst = -std::numeric_limits<double>::infinity();
    for (std::size_t t = 0; t < s.size(); ++t) {
      const std::size_t i = std::min(t, band.mean.size() - 1);
      worst = std::max(worst, (s[t] - band.mean[i]) / band.scale[i]);
    }
    r.push_back(worst);
  }
  std::sort(r.begin(), r.end());
  const double n = static_cast<double>(r.size());
  const auto k = static_cast<std::size_t>(std::ceil((n + 1) * (1 - alpha) - 1e-12));
  band.quantile = k > r.size() ? std::numeric_limits<double>::infinity() : r[k - 1];
  return band;
}

int FirstExceedance(const ConformalBand& band, const std::vector<double>& series) {
  for (std::size_t t = 0; t < series.size(); ++t) {
    if (series[t] > band.Bound(t)) return static_cast<int>(t);
  }
  return -1;
}

}  // namespace pcid::stats
