// The vector kernels behind SelectivePredictor (selective_predict.h), one per instruction set
// (kernels_sse2.cc, kernels_avx2.cc, kernels_avx512.cc), declared without Eigen so that the files
// compiled for AVX2 and AVX-512 share no inline code with the baseline ones.
#pragma once

#include <cstddef>

namespace pcid::predictors::internal {

// out[i ld + c] = sum_{k < prefix[i]} W[k stride + rows[i]] X[k ld + c] for i < count and
// c < ld, summed from zero in the order of k without fused multiply-adds (row_sums_kernel.inc).
// ld is a multiple of 8; W holds zeros past each row's prefix, and X finite values.
using RowSumsKernel = void (*)(const double* W, std::ptrdiff_t stride, const int* rows,
                               const int* prefix, int count, const double* X, std::ptrdiff_t ld,
                               double* out);
void RowSumsSse2(const double* W, std::ptrdiff_t stride, const int* rows, const int* prefix,
                 int count, const double* X, std::ptrdiff_t ld, double* out);
void RowSumsAvx2(const double* W, std::ptrdiff_t stride, const int* rows, const int* prefix,
                 int count, const double* X, std::ptrdiff_t ld, double* out);
void RowSumsAvx512(const double* W, std::ptrdiff_t stride, const int* rows, const int* prefix,
                   int count, const double* X, std::ptrdiff_t ld, double* out);

// The widest kernel the processor (and its operating system) runs.
RowSumsKernel BestRowSums();

}  // namespace pcid::predictors::internal
