// The vector kernels behind SelectivePredictor (selective_predict.h), one per instruction set
// (kernels_sse2.cc, kernels_avx2.cc, kernels_avx512.cc), declared without Eigen so that the files
// compiled for AVX2 and AVX-512 share no inline code with the baseline ones.
#pragma once

#include <cstddef>

namespace pcid::predictors::internal {

// The selected rows of a weight matrix, packed input by input: P[k np + i] is row i's weight on
// input k, np a multiple of 16 (rows count .. np - 1 are read and their results discarded); a
// bias likewise, bias[i] row i's. For rows i < count (row_sums_kernel.inc):
//
//   RowSums:        out[i ld + c] = sum_{k < prefix[i]} P[k np + i] X[k ld + c]
//                   (+ bias[i] where bias is not null) (+ the previous out[i ld + c] where
//                   accumulate), c < ld, ld even;
//   RowSumsAcross:  the same for one column, X[k] and out[i],
//
// summed from zero in the order of k without fused multiply-adds, then the bias, then the
// previous value added. P holds zeros past each row's prefix, X finite values.
using RowSumsKernel = void (*)(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                               const double* X, std::ptrdiff_t ld, const double* bias,
                               bool accumulate, double* out);
using RowSumsAcrossKernel = void (*)(const double* P, std::ptrdiff_t np, const int* prefix,
                                     int count, const double* X, const double* bias,
                                     bool accumulate, double* out);
void RowSumsSse2(const double* P, std::ptrdiff_t np, const int* prefix, int count, const double* X,
                 std::ptrdiff_t ld, const double* bias, bool accumulate, double* out);
void RowSumsAvx2(const double* P, std::ptrdiff_t np, const int* prefix, int count, const double* X,
                 std::ptrdiff_t ld, const double* bias, bool accumulate, double* out);
void RowSumsAvx512(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                   const double* X, std::ptrdiff_t ld, const double* bias, bool accumulate,
                   double* out);
void RowSumsAcrossSse2(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                       const double* X, const double* bias, bool accumulate, double* out);
void RowSumsAcrossAvx2(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                       const double* X, const double* bias, bool accumulate, double* out);
void RowSumsAcrossAvx512(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                         const double* X, const double* bias, bool accumulate, double* out);

// The widest kernels the processor (and its operating system) runs.
RowSumsKernel BestRowSums();
RowSumsAcrossKernel BestRowSumsAcross();

}  // namespace pcid::predictors::internal
