// The single-precision matrix product of the float line-search fits (FloatLeastSquares,
// mlp_float.h), written once over the float vector interface of the including file
// (kernels_<isa>.cc): VF, kFLanes, LoadF, StoreF, LoadFirstF, StoreFirstF (the first
// n < kFLanes lanes), Set1F, AddF, MulF, ZeroF.
//
// A is m x k, column-major with leading dimension lda; B(p, c) = B[p rs + c cs]; C is m x n,
// column-major with leading dimension ldc. For every i < m, c < n,
//
//   C(i, c) = sum_{p = 0}^{k - 1} A(i, p) B(p, c)   (+ the C(i, c) before, when accumulate),
//
// the sum taken from zero in the order of p, each product and sum rounded to float on its own (no
// fused multiply-add), then added to the previous value: the same operations in the same order
// for every lane width, so the SSE2 and AVX2 kernels give the same bits, and no cache size enters
// the order.
//
// C is taken in panels of kPanelRows rows (A's panel, 64 rows x k, stays in the core's L2 while
// every column of B passes it), each in blocks of two vectors of rows by four columns: eight
// independent sums, with the block's rows of A loaded once per p and four values of B broadcast.

constexpr int kPanelRows = 64;

// MV vectors of rows (i ..; the last holding `lanes` lanes when kPartial) by NR columns (c ..).
template <int MV, int NR, bool kPartial>
inline void SgemmBlock(int k, const float* A, std::ptrdiff_t lda, const float* B, std::ptrdiff_t rs,
                       std::ptrdiff_t cs, bool accumulate, float* C, std::ptrdiff_t ldc,
                       int lanes) {
  constexpr auto kL = static_cast<std::ptrdiff_t>(kFLanes);
  VF acc[NR][MV];
  for (int r = 0; r < NR; ++r) {
    for (int v = 0; v < MV; ++v) acc[r][v] = ZeroF();
  }
  const float* a = A;
  const float* b = B;
  for (int p = 0; p < k; ++p, a += lda, b += rs) {
    VF as[MV];
    for (int v = 0; v + 1 < MV; ++v) as[v] = LoadF(a + v * kL);
    as[MV - 1] = kPartial ? LoadFirstF(a + (MV - 1) * kL, lanes) : LoadF(a + (MV - 1) * kL);
    for (int r = 0; r < NR; ++r) {
      const VF w = Set1F(b[r * cs]);
      for (int v = 0; v < MV; ++v) acc[r][v] = AddF(acc[r][v], MulF(as[v], w));
    }
  }
  for (int r = 0; r < NR; ++r) {
    float* c = C + r * ldc;
    for (int v = 0; v < MV; ++v) {
      const bool partial = kPartial && v + 1 == MV;
      VF out = acc[r][v];
      if (accumulate) {
        out = AddF(partial ? LoadFirstF(c + v * kL, lanes) : LoadF(c + v * kL), out);
      }
      if (partial) {
        StoreFirstF(c + v * kL, out, lanes);
      } else {
        StoreF(c + v * kL, out);
      }
    }
  }
}

// The m <= kPanelRows rows of one panel against the columns c .. c + NR - 1.
template <int NR>
inline void SgemmPanelColumns(int m, int k, const float* A, std::ptrdiff_t lda, const float* B,
                              std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, float* C,
                              std::ptrdiff_t ldc) {
  constexpr int kL = static_cast<int>(kFLanes);
  int i = 0;
  for (; i + 2 * kL <= m; i += 2 * kL) {
    SgemmBlock<2, NR, false>(k, A + i, lda, B, rs, cs, accumulate, C + i, ldc, 0);
  }
  for (; i + kL <= m; i += kL) {
    SgemmBlock<1, NR, false>(k, A + i, lda, B, rs, cs, accumulate, C + i, ldc, 0);
  }
  if (i < m) SgemmBlock<1, NR, true>(k, A + i, lda, B, rs, cs, accumulate, C + i, ldc, m - i);
}

inline void Sgemm(int m, int n, int k, const float* A, std::ptrdiff_t lda, const float* B,
                  std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, float* C,
                  std::ptrdiff_t ldc) {
  for (int i = 0; i < m; i += kPanelRows) {
    const int rows = m - i < kPanelRows ? m - i : kPanelRows;
    int c = 0;
    for (; c + 4 <= n; c += 4) {
      SgemmPanelColumns<4>(rows, k, A + i, lda, B + c * cs, rs, cs, accumulate, C + i + c * ldc,
                           ldc);
    }
    for (; c < n; ++c) {
      SgemmPanelColumns<1>(rows, k, A + i, lda, B + c * cs, rs, cs, accumulate, C + i + c * ldc,
                           ldc);
    }
  }
}
