// The MLPs' activations over a contiguous array, fast and bit-identical to the Eigen array
// expressions they replace:
//
//   tanh   post = 1 - 2 / (exp(2 pre) + 1),          slope = 1 - post^2
//   silu   s = 1 / (1 + exp(-pre)),  post = pre s,   slope = s (1 + pre (1 - s))
//
// where exp is Eigen 3.4's vectorized exponential (the Cephes rational approximation of
// Eigen's pexp_double) on every full pair of elements and std::exp on a last odd element,
// exactly as Eigen evaluates such an expression on an aligned dynamic array with SSE2 packets.
// The replica differs from Eigen's code only in how it scales by 2^n (one exact two-step
// multiplication instead of four), which gives the same bits for every finite input, and it runs
// on AVX-512F or AVX2 where the processor has them (runtime dispatch; eight or four lanes, the
// same bits), so fitted networks, stored scores and online scoring agree whichever path a
// machine takes.
#pragma once

#include <cstddef>

namespace pcid::predictors {

// `slope` may be null (forward evaluation only). The arrays may not overlap, except pre == post.
void TanhActivation(const double* pre, double* post, double* slope, std::size_t n);
void SiluActivation(const double* pre, double* post, double* slope, std::size_t n);

// Which implementation runs: "avx512", "avx2" or "sse2".
const char* ActivationKernel();

namespace internal {
// The kernels on elements [0, n) with n even, for the dispatcher and the tests.
void TanhPairsSse2(const double* pre, double* post, double* slope, std::size_t n);
void SiluPairsSse2(const double* pre, double* post, double* slope, std::size_t n);
void TanhPairsAvx2(const double* pre, double* post, double* slope, std::size_t n);
void SiluPairsAvx2(const double* pre, double* post, double* slope, std::size_t n);
void TanhPairsAvx512(const double* pre, double* post, double* slope, std::size_t n);
void SiluPairsAvx512(const double* pre, double* post, double* slope, std::size_t n);
bool HaveAvx2();
bool HaveAvx512();  // AVX-512F, with the operating system saving its registers
}  // namespace internal

}  // namespace pcid::predictors
