// The functional conformal band (stats/conformal.h): its definition on a hand example, and its
// promise on exchangeable series -- fresh nominal series leave the band at a rate at most alpha
// (and not far below it), for alpha 0.05 and 0.10.
#include "stats/conformal.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "stats/random.h"

namespace pcid::stats {
namespace {

TEST(ConformalBand, HandExample) {
  // Fit: mu = (1, 2), s = (1, 1) (sample std of {0, 1, 2} and {1, 2, 3}).
  const std::vector<std::vector<double>> fit = {{0.0, 1.0}, {1.0, 2.0}, {2.0, 3.0}};
  // R_i = max_t (x - mu) / s: 0.5, 2, -1, 3 -> sorted -1, 0.5, 2, 3; n = 4.
  const std::vector<std::vector<double>> cal = {{1.5, 2.0}, {0.0, 4.0}, {0.0, 1.0}, {4.0}};
  // alpha = 0.4: k = ceil(5 * 0.6) = 3 -> q = 2.
  const ConformalBand b = FitConformalBand(fit, cal, 0.4);
  EXPECT_EQ(b.quantile, 2.0);
  EXPECT_EQ(b.Bound(0), 3.0);
  EXPECT_EQ(b.Bound(1), 4.0);
  EXPECT_EQ(b.Bound(7), 4.0);                         // past the fitted times, the last one's
  EXPECT_EQ(FirstExceedance(b, {3.0, 4.0, 4.5}), 2);  // equal is inside
  EXPECT_EQ(FirstExceedance(b, {3.5}), 0);
  EXPECT_EQ(FirstExceedance(b, {1.0, 1.0}), -1);
  // alpha = 0.1: k = ceil(4.5) = 5 > n -> no alarm possible.
  EXPECT_TRUE(std::isinf(FitConformalBand(fit, cal, 0.1).quantile));
  EXPECT_THROW(FitConformalBand({{1.0}}, cal, 0.1), std::invalid_argument);
  EXPECT_THROW(FitConformalBand(fit, {{NAN}}, 0.1), std::invalid_argument);
  EXPECT_THROW(FitConformalBand(fit, cal, 1.0), std::invalid_argument);
}

// Nominal series: a drifting mean, noise growing with t, random lengths.
std::vector<double> Series(Rng& rng) {
  const int length = 10 + static_cast<int>(rng.Uniform() * 30);
  std::vector<double> s;
  for (int t = 0; t < length; ++t) s.push_back(0.1 * t + (1.0 + 0.05 * t) * rng.Normal());
  return s;
}

TEST(ConformalBand, FreshNominalSeriesLeaveItAtMostAtRateAlpha) {
  Rng rng(7);
  for (double alpha : {0.05, 0.10}) {
    double rate = 0;
    const int bands = 40, fresh = 500;
    for (int b = 0; b < bands; ++b) {
      std::vector<std::vector<double>> fit, cal;
      for (int i = 0; i < 50; ++i) fit.push_back(Series(rng));
      for (int i = 0; i < 99; ++i) cal.push_back(Series(rng));
      const ConformalBand band = FitConformalBand(fit, cal, alpha);
      for (int i = 0; i < fresh; ++i) rate += FirstExceedance(band, Series(rng)) >= 0;
    }
    rate /= bands * fresh;
    // Marginally, alpha - 1 / (n + 1) <= rate <= alpha; 20,000 draws over 40 bands.
    EXPECT_LE(rate, alpha + 0.01) << alpha;
    EXPECT_GE(rate, alpha - 0.01 - 0.01) << alpha;
  }
}

}  // namespace
}  // namespace pcid::stats
