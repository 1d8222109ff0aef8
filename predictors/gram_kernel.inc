// The Gram kernel of the Levenberg-Marquardt fits (levenberg_marquardt.h), written once over the
// vector interface of the including file (kernels_<isa>.cc): V, kLanes, Load, Store, LoadFirst,
// StoreFirst (the first n < kLanes lanes), Set1, Add, Mul, Zero.
//
// J is a block of `rows` rows of a Jacobian, row-major with leading dimension ld (row k holds
// the derivatives of residual k by every parameter). For every i <= j < cols,
//
//   C[i ldc + j] = C[i ldc + j] + sum_{k = 0}^{rows - 1} J[k ld + i] J[k ld + j],
//
// the sum taken from zero in the order of k, each product and each sum rounded on its own (no
// fused multiply-add), then added to what C held: every element gets the same operations in
// the same order whatever the lane width, so the SSE2, AVX2 and AVX-512 kernels give the same
// bits. Entries with i - 3 <= j < i (inside the 4 x 4 blocks on the diagonal) are written too,
// with their own sums; the rest of the lower triangle is not touched.
//
// C's rows are taken four at a time against two vectors of its columns: eight independent sums,
// enough to hide an add's latency, with the block's eight column values loaded once per row of
// J and the four row values broadcast.

// NU rows of C (i ..) against NV vectors of columns (j ..), the last holding `lanes` lanes when
// kPartial.
template <int NU, int NV, bool kPartial>
inline void GramBlock(const double* J, std::ptrdiff_t ld, int rows, std::ptrdiff_t i,
                      std::ptrdiff_t j, double* C, std::ptrdiff_t ldc, int lanes) {
  constexpr auto kL = static_cast<std::ptrdiff_t>(kLanes);
  V acc[NU][NV];
  for (int u = 0; u < NU; ++u) {
    for (int v = 0; v < NV; ++v) acc[u][v] = Zero();
  }
  const double* row = J;
  for (int k = 0; k < rows; ++k, row += ld) {
    V xs[NV];
    for (int v = 0; v + 1 < NV; ++v) xs[v] = Load(row + j + v * kL);
    xs[NV - 1] =
        kPartial ? LoadFirst(row + j + (NV - 1) * kL, lanes) : Load(row + j + (NV - 1) * kL);
    for (int u = 0; u < NU; ++u) {
      const V w = Set1(row[i + u]);
      for (int v = 0; v < NV; ++v) acc[u][v] = Add(acc[u][v], Mul(w, xs[v]));
    }
  }
  for (int u = 0; u < NU; ++u) {
    double* c = C + (i + u) * ldc + j;
    for (int v = 0; v < NV; ++v) {
      if (kPartial && v + 1 == NV) {
        StoreFirst(c + v * kL, Add(LoadFirst(c + v * kL, lanes), acc[u][v]), lanes);
      } else {
        Store(c + v * kL, Add(Load(c + v * kL), acc[u][v]));
      }
    }
  }
}

// NU rows of C (i ..) against every column from i on.
template <int NU>
inline void GramRows(const double* J, std::ptrdiff_t ld, int rows, std::ptrdiff_t cols,
                     std::ptrdiff_t i, double* C, std::ptrdiff_t ldc) {
  constexpr auto kL = static_cast<std::ptrdiff_t>(kLanes);
  std::ptrdiff_t j = i;
  for (; j + 2 * kL <= cols; j += 2 * kL) GramBlock<NU, 2, false>(J, ld, rows, i, j, C, ldc, 0);
  for (; j + kL <= cols; j += kL) GramBlock<NU, 1, false>(J, ld, rows, i, j, C, ldc, 0);
  if (j < cols) GramBlock<NU, 1, true>(J, ld, rows, i, j, C, ldc, static_cast<int>(cols - j));
}

inline void GramUpper(const double* J, std::ptrdiff_t ld, int rows, int cols, double* C,
                      std::ptrdiff_t ldc) {
  std::ptrdiff_t i = 0;
  for (; i + 4 <= cols; i += 4) GramRows<4>(J, ld, rows, cols, i, C, ldc);
  for (; i < cols; ++i) GramRows<1>(J, ld, rows, cols, i, C, ldc);
}
