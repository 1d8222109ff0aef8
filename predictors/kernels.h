// The vector kernels behind SelectivePredictor (selective_predict.h) and the
// Levenberg-Marquardt fits (levenberg_marquardt.h), one per instruction set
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

// The upper triangle of a Jacobian block's Gram matrix added into C (gram_kernel.inc):
//   C[i ldc + j] += sum_{k < rows} J[k ld + i] J[k ld + j],  i <= j < cols,
// summed from zero in the order of k without fused multiply-adds, then added to C.
using GramKernel = void (*)(const double* J, std::ptrdiff_t ld, int rows, int cols, double* C,
                            std::ptrdiff_t ldc);
void GramUpperSse2(const double* J, std::ptrdiff_t ld, int rows, int cols, double* C,
                   std::ptrdiff_t ldc);
void GramUpperAvx2(const double* J, std::ptrdiff_t ld, int rows, int cols, double* C,
                   std::ptrdiff_t ldc);
void GramUpperAvx512(const double* J, std::ptrdiff_t ld, int rows, int cols, double* C,
                     std::ptrdiff_t ldc);

// C = A B (+ C when accumulate), A m x k column-major, B(p, c) = B[p rs + c cs], C m x n
// column-major (gemm_kernel.inc): each element summed from zero in the order of p without fused
// multiply-adds, then added to C.
using GemmKernel = void (*)(int m, int n, int k, const double* A, std::ptrdiff_t lda,
                            const double* B, std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate,
                            double* C, std::ptrdiff_t ldc);
void GemmSse2(int m, int n, int k, const double* A, std::ptrdiff_t lda, const double* B,
              std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, double* C, std::ptrdiff_t ldc);
void GemmAvx2(int m, int n, int k, const double* A, std::ptrdiff_t lda, const double* B,
              std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, double* C, std::ptrdiff_t ldc);
void GemmAvx512(int m, int n, int k, const double* A, std::ptrdiff_t lda, const double* B,
                std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, double* C,
                std::ptrdiff_t ldc);

// The same product in single precision (sgemm_kernel.inc), each element summed in float from
// zero in the order of p without fused multiply-adds: for FloatLeastSquares (mlp_float.h). An
// AVX-512 processor runs the AVX2 kernel (the bits are the same).
using SgemmKernel = void (*)(int m, int n, int k, const float* A, std::ptrdiff_t lda,
                             const float* B, std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate,
                             float* C, std::ptrdiff_t ldc);
void SgemmSse2(int m, int n, int k, const float* A, std::ptrdiff_t lda, const float* B,
               std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, float* C, std::ptrdiff_t ldc);
void SgemmAvx2(int m, int n, int k, const float* A, std::ptrdiff_t lda, const float* B,
               std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, float* C, std::ptrdiff_t ldc);

// The widest kernels the processor (and its operating system) runs.
RowSumsKernel BestRowSums();
RowSumsAcrossKernel BestRowSumsAcross();
GramKernel BestGramUpper();
GemmKernel BestGemm();
SgemmKernel BestSgemm();

}  // namespace pcid::predictors::internal
