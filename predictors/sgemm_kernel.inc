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
// C is taken in panels of kPanelRows rows, each in blocks of two vectors of rows by four columns:
// eight independent sums, with the block's rows of A loaded once per p and four values of B
// broadcast. Where k <= kMaxPackedDepth, a panel of A is first copied strip by strip (two vectors
// of rows, contiguous in p) and each group of four columns of B likewise, so that the loads run
// through consecutive addresses: a weight matrix's leading dimension (384 floats, say) otherwise
// maps its column strips onto a few of L1's sets. Packing moves values, not the order of any sum.

constexpr int kPanelRows = 64;
constexpr int kMaxPackedDepth = 512;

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

// The first `rows` rows of A into `pack`, strip by strip of S = 2 kFLanes rows: row r of strip s
// at pack[(s k + p) S + r].
inline void PackPanel(int rows, int k, const float* A, std::ptrdiff_t lda, float* pack) {
  constexpr int S = 2 * static_cast<int>(kFLanes);
  for (int s = 0; s * S < rows; ++s) {
    const int n = rows - s * S < S ? rows - s * S : S;
    float* out = pack + static_cast<std::ptrdiff_t>(s) * k * S;
    for (int p = 0; p < k; ++p, out += S) {
      const float* a = A + s * S + p * lda;
      for (int r = 0; r < n; ++r) out[r] = a[r];
    }
  }
}

// The rows of one packed panel against NR packed columns (B(p, r) at b[p NR + r]).
template <int NR>
inline void SgemmPackedColumns(int m, int k, const float* pack, const float* b, bool accumulate,
                               float* C, std::ptrdiff_t ldc) {
  constexpr int kL = static_cast<int>(kFLanes), S = 2 * kL;
  int i = 0;
  for (; i + S <= m; i += S) {
    SgemmBlock<2, NR, false>(k, pack + static_cast<std::ptrdiff_t>(i) * k, S, b, NR, 1, accumulate,
                             C + i, ldc, 0);
  }
  const float* strip = pack + static_cast<std::ptrdiff_t>(i) * k;
  if (i + kL <= m) {
    SgemmBlock<1, NR, false>(k, strip, S, b, NR, 1, accumulate, C + i, ldc, 0);
    strip += kL;
    i += kL;
  }
  if (i < m) SgemmBlock<1, NR, true>(k, strip, S, b, NR, 1, accumulate, C + i, ldc, m - i);
}

// The NR columns of B from B on into b[p NR + r].
template <int NR>
inline void PackColumns(int k, const float* B, std::ptrdiff_t rs, std::ptrdiff_t cs, float* b) {
  for (int p = 0; p < k; ++p) {
    for (int r = 0; r < NR; ++r) b[p * NR + r] = B[p * rs + r * cs];
  }
}

// Deeper products (k > kMaxPackedDepth) straight from A and B.
inline void SgemmUnpacked(int m, int n, int k, const float* A, std::ptrdiff_t lda, const float* B,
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

inline void Sgemm(int m, int n, int k, const float* A, std::ptrdiff_t lda, const float* B,
                  std::ptrdiff_t rs, std::ptrdiff_t cs, bool accumulate, float* C,
                  std::ptrdiff_t ldc) {
  if (k > kMaxPackedDepth) {
    SgemmUnpacked(m, n, k, A, lda, B, rs, cs, accumulate, C, ldc);
    return;
  }
  alignas(64) float panel[kPanelRows * kMaxPackedDepth];  // 128 KiB: a panel of A
  alignas(64) float columns[4 * kMaxPackedDepth];         // four columns of B
  for (int i = 0; i < m; i += kPanelRows) {
    const int rows = m - i < kPanelRows ? m - i : kPanelRows;
    PackPanel(rows, k, A + i, lda, panel);
    int c = 0;
    for (; c + 4 <= n; c += 4) {
      PackColumns<4>(k, B + c * cs, rs, cs, columns);
      SgemmPackedColumns<4>(rows, k, panel, columns, accumulate, C + i + c * ldc, ldc);
    }
    for (; c < n; ++c) {
      PackColumns<1>(k, B + c * cs, rs, cs, columns);
      SgemmPackedColumns<1>(rows, k, panel, columns, accumulate, C + i + c * ldc, ldc);
    }
  }
}
