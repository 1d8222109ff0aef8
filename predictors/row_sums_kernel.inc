// The row-sum kernel of SelectivePredictor (selective_predict.h), written once over the vector
// interface of the including file (kernels_<isa>.cc): V, kLanes, Load, Store, Set1, Add, Mul,
// Zero.
//
//   out[i ld + c] = sum_{k = 0}^{prefix[i] - 1} W[k stride + rows[i]] X[k ld + c],  c in [0, ld)
//
// summed from zero in the order of k, every product and every sum rounded on its own (no fused
// multiply-add): per element, the operations and their order of Eigen 3.4's coefficient-wise
// product (lazyProduct, etor_product_packet_impl) on SSE2, so every lane gives its bits. The
// lanes run over the batch (c), never over k. ld is a multiple of kLanes.
//
// Rows are taken NU at a time, each over NV vectors of lanes, so that NU * NV independent sums
// hide the latency of an add. A block's rows run to the longest prefix among them: past its own
// prefix a row's weights are exact zeros, and adding their products (of finite inputs) leaves a
// nonzero sum as it is, so the bits are those of the row's own prefix (a sum of exactly zero
// may change its sign only).

template <int NU, int NV>
inline void RowSumsBlock(const double* W, std::ptrdiff_t stride, const int* rows,
                         const int* prefix, const double* X, std::ptrdiff_t ld, double* out) {
  int n = 0;
  for (int u = 0; u < NU; ++u) n = prefix[u] > n ? prefix[u] : n;
  V acc[NU][NV];
  for (int u = 0; u < NU; ++u) {
    for (int v = 0; v < NV; ++v) acc[u][v] = Zero();
  }
  const double* x = X;
  for (int k = 0; k < n; ++k, x += ld) {
    V xs[NV];
    for (int v = 0; v < NV; ++v) xs[v] = Load(x + v * static_cast<std::ptrdiff_t>(kLanes));
    for (int u = 0; u < NU; ++u) {
      const V w = Set1(W[k * stride + rows[u]]);
      for (int v = 0; v < NV; ++v) acc[u][v] = Add(acc[u][v], Mul(w, xs[v]));
    }
  }
  for (int u = 0; u < NU; ++u) {
    for (int v = 0; v < NV; ++v) {
      Store(out + u * ld + v * static_cast<std::ptrdiff_t>(kLanes), acc[u][v]);
    }
  }
}

// Rows NU at a time (then one at a time), over NV vectors of lanes starting at lane c.
template <int NU, int NV>
inline void RowSumsColumns(const double* W, std::ptrdiff_t stride, const int* rows,
                           const int* prefix, int count, const double* X, std::ptrdiff_t ld,
                           double* out, std::ptrdiff_t c) {
  int i = 0;
  for (; i + NU <= count; i += NU) {
    RowSumsBlock<NU, NV>(W, stride, rows + i, prefix + i, X + c, ld, out + i * ld + c);
  }
  for (; i < count; ++i) {
    RowSumsBlock<1, NV>(W, stride, rows + i, prefix + i, X + c, ld, out + i * ld + c);
  }
}

inline void RowSums(const double* W, std::ptrdiff_t stride, const int* rows, const int* prefix,
                    int count, const double* X, std::ptrdiff_t ld, double* out) {
  constexpr auto kL = static_cast<std::ptrdiff_t>(kLanes);
  std::ptrdiff_t c = 0;
  for (; c + 4 * kL <= ld; c += 4 * kL) {  // two rows of four vectors: eight sums
    RowSumsColumns<2, 4>(W, stride, rows, prefix, count, X, ld, out, c);
  }
  for (; c + 2 * kL <= ld; c += 2 * kL) {  // four rows of two vectors
    RowSumsColumns<4, 2>(W, stride, rows, prefix, count, X, ld, out, c);
  }
  for (; c < ld; c += kL) {  // eight rows of one vector
    RowSumsColumns<8, 1>(W, stride, rows, prefix, count, X, ld, out, c);
  }
}
