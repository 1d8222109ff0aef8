// The vector kernels (activation.h, kernels.h) on AVX2, four lanes; compiled with -mavx2 (no FMA:
// Eigen's pmadd does not fuse) and called only where the processor has AVX2. It includes no Eigen
// or other inline code that another translation unit could share, so nothing compiled for AVX2 can
// be linked in place of baseline code.
#include <immintrin.h>

#include <cstddef>

#include "predictors/activation.h"
#include "predictors/kernels.h"

namespace pcid::predictors {
namespace {

using V = __m256d;
constexpr std::size_t kLanes = 4;
inline V Load(const double* p) { return _mm256_loadu_pd(p); }
inline void Store(double* p, V v) { _mm256_storeu_pd(p, v); }
inline V Set1(double v) { return _mm256_set1_pd(v); }
inline V Zero() { return _mm256_setzero_pd(); }
// The first n < 4 lanes (the rest zero on loading, untouched on storing).
inline __m256i FirstLanes(int n) {
  return _mm256_cmpgt_epi64(_mm256_set1_epi64x(n), _mm256_setr_epi64x(0, 1, 2, 3));
}
inline V LoadFirst(const double* p, int n) { return _mm256_maskload_pd(p, FirstLanes(n)); }
inline void StoreFirst(double* p, V v, int n) { _mm256_maskstore_pd(p, FirstLanes(n), v); }
inline V Add(V a, V b) { return _mm256_add_pd(a, b); }
inline V Sub(V a, V b) { return _mm256_sub_pd(a, b); }
inline V Mul(V a, V b) { return _mm256_mul_pd(a, b); }
inline V Div(V a, V b) { return _mm256_div_pd(a, b); }
inline V Min(V a, V b) { return _mm256_min_pd(b, a); }
inline V Max(V a, V b) { return _mm256_max_pd(b, a); }
inline V Floor(V x) { return _mm256_floor_pd(x); }
inline V Pow2(V e) {
  const V biased = _mm256_add_pd(e, _mm256_set1_pd(1023.0 + 4503599627370496.0));
  return _mm256_castsi256_pd(_mm256_slli_epi64(_mm256_castpd_si256(biased), 52));
}

// Eight float lanes, for the single-precision product (sgemm_kernel.inc).
using VF = __m256;
constexpr std::size_t kFLanes = 8;
inline VF LoadF(const float* p) { return _mm256_loadu_ps(p); }
inline void StoreF(float* p, VF v) { _mm256_storeu_ps(p, v); }
inline VF Set1F(float v) { return _mm256_set1_ps(v); }
inline VF ZeroF() { return _mm256_setzero_ps(); }
inline __m256i FirstFloatLanes(int n) {
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
}
inline VF LoadFirstF(const float* p, int n) { return _mm256_maskload_ps(p, FirstFloatLanes(n)); }
inline void StoreFirstF(float* p, VF v, int n) { _mm256_maskstore_ps(p, FirstFloatLanes(n), v); }
inline VF AddF(VF a, VF b) { return _mm256_add_ps(a, b); }
inline VF MulF(VF a, VF b) { return _mm256_mul_ps(a, b); }

#include "predictors/activation_kernel.inc"
#include "predictors/gemm_kernel.inc"
#include "predictors/gram_kernel.inc"
#include "predictors/row_sums_kernel.inc"
#include "predictors/sgemm_kernel.inc"

}  // namespace

namespace internal {
void TanhPairsAvx2(const double* pre, double* post, double* slope, std::size_t n) {
  const std::size_t quads = n / 4 * 4;
  TanhPairs(pre, post, slope, quads);
  if (quads < n)
    TanhPairsSse2(pre + quads, post + quads, slope ? slope + quads : nullptr, n - quads);
}
void SiluPairsAvx2(const double* pre, double* post, double* slope, std::size_t n) {
  const std::size_t quads = n / 4 * 4;
  SiluPairs(pre, post, slope, quads);
  if (quads < n)
    SiluPairsSse2(pre + quads, post + quads, slope ? slope + quads : nullptr, n - quads);
}
void RowSumsAvx2(const double* P, std::ptrdiff_t np, const int* prefix, int count, const double* X,
                 std::ptrdiff_t ld, const double* bias, bool accumulate, double* out) {
  RowSums(P, np, prefix, count, X, ld, out, RowSumsOut{bias, accumulate});
}
void RowSumsAcrossAvx2(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                       const double* X, const double* bias, bool accumulate, double* out) {
  RowSumsAcross(P, np, prefix, count, X, out, RowSumsOut{bias, accumulate});
}
void GramUpperAvx2(const double* J, std::ptrdiff_t ld, int rows, int cols, double* C,
                   std::ptrdiff_t ldc) {
  GramUpper(J, ld, rows, cols, C, ldc);
}
void GemmAvx2(int m, int n, int k, const double* A, std::ptrdiff_t lda, const double* B,
              std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, double* C,
              std::ptrdiff_t ldc) {
  Gemm(m, n, k, A, lda, B, rs, cs, accumulate, C, ldc);
}
void SgemmAvx2(int m, int n, int k, const float* A, std::ptrdiff_t lda, const float* B,
               std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, float* C,
               std::ptrdiff_t ldc) {
  Sgemm(m, n, k, A, lda, B, rs, cs, accumulate, C, ldc);
}
}  // namespace internal

}  // namespace pcid::predictors
