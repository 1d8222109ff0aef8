#include "predictors/activation.h"

#include <cmath>

#include "predictors/kernels.h"

namespace pcid::predictors {
namespace internal {

bool HaveAvx2() {
  static const bool have = __builtin_cpu_supports("avx2");
  return have;
}

// libgcc's feature test also checks that the operating system saves the AVX-512 state (XCR0).
// The AVX-512 kernels hand their tails to the AVX2 ones, so both are required.
bool HaveAvx512() {
  static const bool have = __builtin_cpu_supports("avx512f") && HaveAvx2();
  return have;
}

RowSumsKernel BestRowSums() {
  if (HaveAvx512()) return RowSumsAvx512;
  return HaveAvx2() ? RowSumsAvx2 : RowSumsSse2;
}

RowSumsAcrossKernel BestRowSumsAcross() {
  if (HaveAvx512()) return RowSumsAcrossAvx512;
  return HaveAvx2() ? RowSumsAcrossAvx2 : RowSumsAcrossSse2;
}

GemmKernel BestGemm() {
  if (HaveAvx512()) return GemmAvx512;
  return HaveAvx2() ? GemmAvx2 : GemmSse2;
}

SgemmKernel BestSgemm() { return HaveAvx2() ? SgemmAvx2 : SgemmSse2; }

GramKernel BestGramUpper() {
  if (HaveAvx512()) return GramUpperAvx512;
  return HaveAvx2() ? GramUpperAvx2 : GramUpperSse2;
}

}  // namespace internal

namespace {

using PairsKernel = void (*)(const double*, double*, double*, std::size_t);

PairsKernel BestTanh() {
  if (internal::HaveAvx512()) return internal::TanhPairsAvx512;
  return internal::HaveAvx2() ? internal::TanhPairsAvx2 : internal::TanhPairsSse2;
}

PairsKernel BestSilu() {
  if (internal::HaveAvx512()) return internal::SiluPairsAvx512;
  return internal::HaveAvx2() ? internal::SiluPairsAvx2 : internal::SiluPairsSse2;
}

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
  static const PairsKernel pairs_kernel = BestTanh();
  pairs_kernel(pre, post, slope, pairs);
  if (pairs < n) TanhScalar(pre[pairs], post + pairs, slope ? slope + pairs : nullptr);
}

void SiluActivation(const double* pre, double* post, double* slope, std::size_t n) {
  const std::size_t pairs = n / 2 * 2;
  static const PairsKernel pairs_kernel = BestSilu();
  pairs_kernel(pre, post, slope, pairs);
  if (pairs < n) SiluScalar(pre[pairs], post + pairs, slope ? slope + pairs : nullptr);
}

const char* ActivationKernel() {
  if (internal::HaveAvx512()) return "avx512";
  return internal::HaveAvx2() ? "avx2" : "sse2";
}

}  // namespace pcid::predictors
