// The matrix product of the networks' batched passes (Mlp::Forward, Predict, Backward), written
// once over the vector interface of the including file (kernels_<isa>.cc): V, kLanes, Load,
// Store, LoadFirst, StoreFirst (the first n < kLanes lanes), Set1, Add, Mul, Zero.
//
// A is m x k, column-major with leading dimension lda; B is k x n with B(p, c) = B[p rs + c cs]
// (rs = 1, cs = ldb for a column-major B; rs = ldb, cs = 1 for the transpose of one); C is m x n,
// column-major with leading dimension ldc. For every i < m, c < n,
//
//   C(i, c) = sum_{p = 0}^{k - 1} A(i, p) B(p, c)   (+ the C(i, c) before, when accumulate),
//
// the sum taken from zero in the order of p, each product and sum rounded on its own (no fused
// multiply-add), then added to the previous value: the same operations in the same order for
// every lane width, so the SSE2, AVX2 and AVX-512 kernels give the same bits, and no cache size
// enters the order (Eigen's GEMM sums in blocks sized from the caches).
//
// C is taken in blocks of two vectors of rows by four columns: eight independent sums, with the
// block's rows of A loaded once per p and the four values of B broadcast.

// MV vectors of rows (i ..; the last holding `lanes` lanes when kPartial) by NR columns (c ..).
template <int MV, int NR, bool kPartial>
inline void GemmBlock(int k, const double* A, std::ptrdiff_t lda, const double* B,
                      std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, double* C,
                      std::ptrdiff_t ldc, int lanes) {
  constexpr auto kL = static_cast<std::ptrdiff_t>(kLanes);
  V acc[NR][MV];
  for (int r = 0; r < NR; ++r) {
    for (int v = 0; v < MV; ++v) acc[r][v] = Zero();
  }
  const double* a = A;
  const double* b = B;
  for (int p = 0; p < k; ++p, a += lda, b += rs) {
    V as[MV];
    for (int v = 0; v + 1 < MV; ++v) as[v] = Load(a + v * kL);
    as[MV - 1] = kPartial ? LoadFirst(a + (MV - 1) * kL, lanes) : Load(a + (MV - 1) * kL);
    for (int r = 0; r < NR; ++r) {
      const V w = Set1(b[r * cs]);
      for (int v = 0; v < MV; ++v) acc[r][v] = Add(acc[r][v], Mul(as[v], w));
    }
  }
  for (int r = 0; r < NR; ++r) {
    double* c = C + r * ldc;
    for (int v = 0; v < MV; ++v) {
      const bool partial = kPartial && v + 1 == MV;
      V out = acc[r][v];
      if (accumulate) out = Add(partial ? LoadFirst(c + v * kL, lanes) : Load(c + v * kL), out);
      if (partial) {
        StoreFirst(c + v * kL, out, lanes);
      } else {
        Store(c + v * kL, out);
      }
    }
  }
}

// Every row block of the columns c .. c + NR - 1.
template <int NR>
inline void GemmColumns(int m, int k, const double* A, std::ptrdiff_t lda, const double* B,
                        std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, double* C,
                        std::ptrdiff_t ldc) {
  constexpr int kL = static_cast<int>(kLanes);
  int i = 0;
  for (; i + 2 * kL <= m; i += 2 * kL) {
    GemmBlock<2, NR, false>(k, A + i, lda, B, rs, cs, accumulate, C + i, ldc, 0);
  }
  for (; i + kL <= m; i += kL) {
    GemmBlock<1, NR, false>(k, A + i, lda, B, rs, cs, accumulate, C + i, ldc, 0);
  }
  if (i < m) GemmBlock<1, NR, true>(k, A + i, lda, B, rs, cs, accumulate, C + i, ldc, m - i);
}

inline void Gemm(int m, int n, int k, const double* A, std::ptrdiff_t lda, const double* B,
                 std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, double* C,
                 std::ptrdiff_t ldc) {
  int c = 0;
  for (; c + 4 <= n; c += 4) {
    GemmColumns<4>(m, k, A, lda, B + c * cs, rs, cs, accumulate, C + c * ldc, ldc);
  }
  for (; c < n; ++c) GemmColumns<1>(m, k, A, lda, B + c * cs, rs, cs, accumulate, C + c * ldc, ldc);
}
