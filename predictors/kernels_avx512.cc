// The vector kernels (activation.h, kernels.h) on AVX-512F, eight lanes; compiled with -mavx512f
// -ffp-contract=off (AVX-512F has fused multiply-adds, which Eigen's pmadd does not use; without
// the flag the compiler would fuse a multiply and an add and change the bits) and called only
// where the processor and operating system run AVX-512F. Like kernels_avx2.cc it includes no
// Eigen or other inline code that another translation unit could share.
#include <immintrin.h>

#include <cstddef>

#include "predictors/activation.h"
#include "predictors/kernels.h"

namespace pcid::predictors {
namespace {

using V = __m512d;
constexpr std::size_t kLanes = 8;
inline V Load(const double* p) { return _mm512_loadu_pd(p); }
inline void Store(double* p, V v) { _mm512_storeu_pd(p, v); }
inline V Set1(double v) { return _mm512_set1_pd(v); }
inline V Zero() { return _mm512_setzero_pd(); }
// The first n < 8 lanes (the rest zero on loading, untouched on storing).
inline __mmask8 FirstLanes(int n) { return static_cast<__mmask8>((1u << n) - 1u); }
inline V LoadFirst(const double* p, int n) { return _mm512_maskz_loadu_pd(FirstLanes(n), p); }
inline void StoreFirst(double* p, V v, int n) { _mm512_mask_storeu_pd(p, FirstLanes(n), v); }
inline V Add(V a, V b) { return _mm512_add_pd(a, b); }
inline V Sub(V a, V b) { return _mm512_sub_pd(a, b); }
inline V Mul(V a, V b) { return _mm512_mul_pd(a, b); }
inline V Div(V a, V b) { return _mm512_div_pd(a, b); }
// The operand order of Eigen's pmin/pmax (b, a), which decides what a NaN gives.
inline V Min(V a, V b) { return _mm512_min_pd(b, a); }
inline V Max(V a, V b) { return _mm512_max_pd(b, a); }
inline V Floor(V x) { return _mm512_roundscale_pd(x, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC); }
inline V Pow2(V e) {
  const V biased = _mm512_add_pd(e, _mm512_set1_pd(1023.0 + 4503599627370496.0));
  return _mm512_castsi512_pd(_mm512_slli_epi64(_mm512_castpd_si512(biased), 52));
}

#include "predictors/activation_kernel.inc"
#include "predictors/gemm_kernel.inc"
#include "predictors/gram_kernel.inc"
#include "predictors/row_sums_kernel.inc"

}  // namespace

namespace internal {
void TanhPairsAvx512(const double* pre, double* post, double* slope, std::size_t n) {
  const std::size_t octets = n / 8 * 8;
  TanhPairs(pre, post, slope, octets);
  if (octets < n)
    TanhPairsAvx2(pre + octets, post + octets, slope ? slope + octets : nullptr, n - octets);
}
void SiluPairsAvx512(const double* pre, double* post, double* slope, std::size_t n) {
  const std::size_t octets = n / 8 * 8;
  SiluPairs(pre, post, slope, octets);
  if (octets < n)
    SiluPairsAvx2(pre + octets, post + octets, slope ? slope + octets : nullptr, n - octets);
}
void RowSumsAvx512(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                   const double* X, std::ptrdiff_t ld, const double* bias, bool accumulate,
                   double* out) {
  RowSums(P, np, prefix, count, X, ld, out, RowSumsOut{bias, accumulate});
}
void RowSumsAcrossAvx512(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                         const double* X, const double* bias, bool accumulate, double* out) {
  RowSumsAcross(P, np, prefix, count, X, out, RowSumsOut{bias, accumulate});
}
void GramUpperAvx512(const double* J, std::ptrdiff_t ld, int rows, int cols, double* C,
                     std::ptrdiff_t ldc) {
  GramUpper(J, ld, rows, cols, C, ldc);
}
void GemmAvx512(int m, int n, int k, const double* A, std::ptrdiff_t lda, const double* B,
                std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, double* C,
                std::ptrdiff_t ldc) {
  Gemm(m, n, k, A, lda, B, rs, cs, accumulate, C, ldc);
}
}  // namespace internal

}  // namespace pcid::predictors
