// The row-sum kernels of SelectivePredictor (selective_predict.h), written once over the vector
// interface of the including file (kernels_<isa>.cc): V, kLanes, Load, Store, LoadFirst,
// StoreFirst (the first n < kLanes lanes), Set1, Add, Mul, Zero.
//
// P holds the selected rows of a weight matrix packed input by input: P[k np + i] is row i's
// weight on input k (np >= count, a multiple of 16; rows count .. np - 1 are read and their
// results discarded, so they may hold anything; bias likewise). For each row i < count,
//
//   s_i = sum_{k = 0}^{prefix[i] - 1} P[k np + i] x_k,   out_i = s_i (+ bias[i]) (+ out_i before)
//
// summed from zero in the order of k, every product and every sum rounded on its own (no fused
// multiply-add), then the bias added, then the sum added to what out held: per element, the
// operations and their order of Eigen 3.4's coefficient-wise product (lazyProduct,
// etor_product_packet_impl) on SSE2 followed by Mlp::Predict's bias and linear-path additions, so
// every lane gives their bits, whichever way the lanes run:
//
//   RowSums        lanes over the batch: x_k = X[k ld + c], out_i = out[i ld + c], c < ld (even)
//   RowSumsAcross  lanes over the rows, one column: x_k = X[k], out_i = out[i]
//
// Rows are taken several at a time so that independent sums hide the latency of an add. A
// block's rows run to the longest prefix among them: past its own prefix a row's weights are
// exact zeros, and adding their products (of finite inputs) leaves a nonzero sum as it is, so the
// bits are those of the row's own prefix (a sum of exactly zero may change its sign only).

struct RowSumsOut {
  const double* bias;  // per packed row; null for none
  bool accumulate;     // add to what out holds
};

template <bool kPartial>
inline V LoadLanes(const double* p, int lanes) {
  if constexpr (kPartial) return LoadFirst(p, lanes);
  return Load(p);
}

template <bool kPartial>
inline void StoreLanes(double* p, V v, int lanes) {
  if constexpr (kPartial) {
    StoreFirst(p, v, lanes);
  } else {
    Store(p, v);
  }
}

inline int LongestPrefix(const int* prefix, int n) {
  int longest = 0;
  for (int u = 0; u < n; ++u) longest = prefix[u] > longest ? prefix[u] : longest;
  return longest;
}

// NU rows (packed rows i.., prefixes prefix[0..NU)) over NV vectors of lanes, the last one holding
// `lanes` lanes when kPartial.
template <int NU, int NV, bool kPartial>
inline void RowSumsBlock(const double* P, std::ptrdiff_t np, const int* prefix, const double* X,
                         std::ptrdiff_t ld, double* out, RowSumsOut mode, std::ptrdiff_t i,
                         int lanes) {
  constexpr auto kL = static_cast<std::ptrdiff_t>(kLanes);
  const int n = LongestPrefix(prefix, NU);
  V acc[NU][NV];
  for (int u = 0; u < NU; ++u) {
    for (int v = 0; v < NV; ++v) acc[u][v] = Zero();
  }
  const double* x = X;
  const double* p = P + i;
  for (int k = 0; k < n; ++k, x += ld, p += np) {
    V xs[NV];
    for (int v = 0; v + 1 < NV; ++v) xs[v] = Load(x + v * kL);
    xs[NV - 1] = LoadLanes<kPartial>(x + (NV - 1) * kL, lanes);
    for (int u = 0; u < NU; ++u) {
      const V w = Set1(p[u]);
      for (int v = 0; v < NV; ++v) acc[u][v] = Add(acc[u][v], Mul(w, xs[v]));
    }
  }
  for (int u = 0; u < NU; ++u) {
    double* o = out + u * ld;
    for (int v = 0; v < NV; ++v) {
      V r = acc[u][v];
      if (mode.bias) r = Add(r, Set1(mode.bias[i + u]));
      const bool last = v + 1 == NV;
      if (mode.accumulate) {
        r = Add(last ? LoadLanes<kPartial>(o + v * kL, lanes) : Load(o + v * kL), r);
      }
      if (last) {
        StoreLanes<kPartial>(o + v * kL, r, lanes);
      } else {
        Store(o + v * kL, r);
      }
    }
  }
}

// Rows NU at a time (then one at a time), over NV vectors of lanes starting at lane c.
template <int NU, int NV, bool kPartial>
inline void RowSumsColumns(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                           const double* X, std::ptrdiff_t ld, double* out, RowSumsOut mode,
                           std::ptrdiff_t c, int lanes) {
  int i = 0;
  for (; i + NU <= count; i += NU) {
    RowSumsBlock<NU, NV, kPartial>(P, np, prefix + i, X + c, ld, out + i * ld + c, mode, i, lanes);
  }
  for (; i < count; ++i) {
    RowSumsBlock<1, NV, kPartial>(P, np, prefix + i, X + c, ld, out + i * ld + c, mode, i, lanes);
  }
}

inline void RowSums(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                    const double* X, std::ptrdiff_t ld, double* out, RowSumsOut mode) {
  constexpr auto kL = static_cast<std::ptrdiff_t>(kLanes);
  constexpr int kFull = static_cast<int>(kLanes);
  std::ptrdiff_t c = 0;
  for (; c + 4 * kL <= ld; c += 4 * kL) {  // two rows of four vectors: eight sums
    RowSumsColumns<2, 4, false>(P, np, prefix, count, X, ld, out, mode, c, kFull);
  }
  for (; c + 2 * kL <= ld; c += 2 * kL) {  // four rows of two vectors
    RowSumsColumns<4, 2, false>(P, np, prefix, count, X, ld, out, mode, c, kFull);
  }
  for (; c + kL <= ld; c += kL) {  // eight rows of one vector
    RowSumsColumns<8, 1, false>(P, np, prefix, count, X, ld, out, mode, c, kFull);
  }
  if (c < ld) {  // a last, partly filled vector
    RowSumsColumns<8, 1, true>(P, np, prefix, count, X, ld, out, mode, c, static_cast<int>(ld - c));
  }
}

// Rows kLanes at a time along the lanes, NB such vectors together (packed rows i .. i + NB kLanes
// - 1, within np).
template <int NB>
inline void RowSumsAcrossBlock(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                               const double* X, double* out, RowSumsOut mode, std::ptrdiff_t i) {
  constexpr auto kL = static_cast<std::ptrdiff_t>(kLanes);
  const auto rows = static_cast<int>(count - i < NB * kL ? count - i : NB * kL);
  const int n = LongestPrefix(prefix + i, rows);
  V acc[NB];
  for (int b = 0; b < NB; ++b) acc[b] = Zero();
  const double* p = P + i;
  for (int k = 0; k < n; ++k, p += np) {
    const V x = Set1(X[k]);
    for (int b = 0; b < NB; ++b) acc[b] = Add(acc[b], Mul(Load(p + b * kL), x));
  }
  for (int b = 0; b < NB; ++b) {
    const std::ptrdiff_t first = i + b * kL;
    if (first >= count) break;
    V r = acc[b];
    if (mode.bias) r = Add(r, Load(mode.bias + first));
    if (first + kL <= count) {
      if (mode.accumulate) r = Add(Load(out + first), r);
      Store(out + first, r);
    } else {
      const auto lanes = static_cast<int>(count - first);
      if (mode.accumulate) r = Add(LoadFirst(out + first, lanes), r);
      StoreFirst(out + first, r, lanes);
    }
  }
}

// np is a multiple of 2 kLanes (selective_predict.cc pads it to 16).
inline void RowSumsAcross(const double* P, std::ptrdiff_t np, const int* prefix, int count,
                          const double* X, double* out, RowSumsOut mode) {
  constexpr auto kL = static_cast<std::ptrdiff_t>(kLanes);
  for (std::ptrdiff_t i = 0; i < count; i += 2 * kL) {
    RowSumsAcrossBlock<2>(P, np, prefix, count, X, out, mode, i);
  }
}
