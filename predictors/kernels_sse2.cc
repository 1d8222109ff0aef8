// The vector kernels on SSE2, two lanes, the baseline of every x86-64 processor: the activations
// (activation.h) and the row sums of SelectivePredictor (kernels.h).
#include <emmintrin.h>

#include <cstddef>
#include <cstring>

#include "predictors/activation.h"
#include "predictors/kernels.h"

namespace pcid::predictors {
namespace {

using V = __m128d;
constexpr std::size_t kLanes = 2;
inline V Load(const double* p) { return _mm_loadu_pd(p); }
inline void Store(double* p, V v) { _mm_storeu_pd(p, v); }
inline V Set1(double v) { return _mm_set1_pd(v); }
inline V Zero() { return _mm_setzero_pd(); }
// One lane (the last row of an odd count across the rows; an even ld never leaves one).
inline V LoadFirst(const double* p, int) { return _mm_load_sd(p); }
inline void StoreFirst(double* p, V v, int) { _mm_store_sd(p, v); }
inline V Add(V a, V b) { return _mm_add_pd(a, b); }
inline V Sub(V a, V b) { return _mm_sub_pd(a, b); }
inline V Mul(V a, V b) { return _mm_mul_pd(a, b); }
inline V Div(V a, V b) { return _mm_div_pd(a, b); }
// The operand order of Eigen's pmin/pmax (b, a), which decides what a NaN gives.
inline V Min(V a, V b) { return _mm_min_pd(b, a); }
inline V Max(V a, V b) { return _mm_max_pd(b, a); }
// floor for |x| < 2^31: truncate, then step down where that rounded up.
inline V Floor(V x) {
  const V t = _mm_cvtepi32_pd(_mm_cvttpd_epi32(x));
  return _mm_sub_pd(t, _mm_and_pd(_mm_cmpgt_pd(t, x), _mm_set1_pd(1.0)));
}
// 2^e: e + 1023 + 2^52 holds e + 1023 in its low mantissa bits; shifted by 52 they are the
// exponent field of 2^e.
inline V Pow2(V e) {
  const V biased = _mm_add_pd(e, _mm_set1_pd(1023.0 + 4503599627370496.0));
  return _mm_castsi128_pd(_mm_slli_epi64(_mm_castpd_si128(biased), 52));
}

// Four float lanes, for the single-precision product (sgemm_kernel.inc); the first n < 4 through
// a zeroed copy.
using VF = __m128;
constexpr std::size_t kFLanes = 4;
inline VF LoadF(const float* p) { return _mm_loadu_ps(p); }
inline void StoreF(float* p, VF v) { _mm_storeu_ps(p, v); }
inline VF Set1F(float v) { return _mm_set1_ps(v); }
inline VF ZeroF() { return _mm_setzero_ps(); }
inline VF LoadFirstF(const float* p, int n) {
  float lanes[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  std::memcpy(lanes, p, sizeof(float) * static_cast<std::size_t>(n));
  return _mm_loadu_ps(lanes);
}
inline void StoreFirstF(float* p, VF v, int n) {
  float lanes[4];
  _mm_storeu_ps(lanes, v);
  std::memcpy(p, lanes, sizeof(float) * static_cast<std::size_t>(n));
}
inline VF AddF(VF a, VF b) { return _mm_add_ps(a, b); }
inline VF MulF(VF a, VF b) { return _mm_mul_ps(a, b); }

#include "predictors/activation_kernel.inc"
#include "predictors/gemm_kernel.inc"
#include "predictors/gram_kernel.inc"
#include "predictors/row_sums_kernel.inc"
#include "predictors/sgemm_kernel.inc"

}  // namespace

namespace internal {
void TanhPairsSse2(const double* pre, double* post, double* slope, std::size_t n) {
  TanhPairs(pre, post, slope, n);
}
void SiluPairsSse2(const double* pre, double* post, double* slope, std::size_t n) {
  SiluPairs(pre, post, slope, n);
}
void RowSumsSse2(const double* P, std::ptrdiff_t np, const int* prefix, int count, const double* X,
                 std::ptrdiff_t ld, const double* bias, bool accumulate, double* out) {
  RowSums(P, np, prefix, count, X, ld, out, RowSumsOut{bias, accumulate});
}
void RowSumsAcrossSse2(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                       const double* X, const double* bias, bool accumulate, double* out) {
  RowSumsAcross(P, np, prefix, count, X, out, RowSumsOut{bias, accumulate});
}
void GramUpperSse2(const double* J, std::ptrdiff_t ld, int rows, int cols, double* C,
                   std::ptrdiff_t ldc) {
  GramUpper(J, ld, rows, cols, C, ldc);
}
void GemmSse2(int m, int n, int k, const double* A, std::ptrdiff_t lda, const double* B,
              std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, double* C,
              std::ptrdiff_t ldc) {
  Gemm(m, n, k, A, lda, B, rs, cs, accumulate, C, ldc);
}
void SgemmSse2(int m, int n, int k, const float* A, std::ptrdiff_t lda, const float* B,
               std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, float* C,
               std::ptrdiff_t ldc) {
  Sgemm(m, n, k, A, lda, B, rs, cs, accumulate, C, ldc);
}
}  // namespace internal

}  // namespace pcid::predictors
