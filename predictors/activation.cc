#include "predictors/activation.h"

#include <cmath>

namespace pcid::predictors {
namespace internal {

bool HaveAvx2() {
  static const bool have = __builtin_cpu_supports("avx2");
  return have;
}

}  // namespace internal

namespace {

// A last odd element, as Eigen's scalar path computes it (std::exp).
void TanhScalar(double pre, double* post, double* slope) {
  const double p = 1.0 - 2.0 / (std::exp(2.0 * pre) + 1.0);
  *post = p;
  if (slope) *slope = 1.0 - p * p;
}

void SiluScalar(double pre, double* post, double* slope) {
  const double s = 1.0 / (1.0 + std::exp(-pre));
  *post = pre * s;
  if (slope) *slope = s * (1.0 + pre * (1.0 - s));
}

}  // namespace

void TanhActivation(const double* pre, double* post, double* slope, std::size_t n) {
  const std::size_t pairs = n / 2 * 2;
  (internal::HaveAvx2() ? internal::TanhPairsAvx2 : internal::TanhPairsSse2)(pre, post, slope,
                                                                             pairs);
  if (pairs < n) TanhScalar(pre[pairs], post + pairs, slope ? slope + pairs : nullptr);
}

void SiluActivation(const double* pre, double* post, double* slope, std::size_t n) {
  const std::size_t pairs = n / 2 * 2;
  (internal::HaveAvx2() ? internal::SiluPairsAvx2 : internal::SiluPairsSse2)(pre, post, slope,
                                                                             pairs);
  if (pairs < n) SiluScalar(pre[pairs], post + pairs, slope ? slope + pairs : nullptr);
}

const char* ActivationKernel() { return internal::HaveAvx2() ? "avx2" : "sse2"; }

}  // namespace pcid::predictors
