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
inline void RowSums(const double* W, std::ptrdiff_t stride, const int* rows, const int* prefix,
                    int count, const double* X, std::ptrdiff_t ld, double* out) {
  constexpr std::ptrdiff_t kBlock = 4 * static_cast<std::ptrdiff_t>(kLanes);
  for (int i = 0; i < count; ++i) {
    const double* w = W + rows[i];
    double* o = out + i * ld;
    const int n = prefix[i];
    std::ptrdiff_t c = 0;
    for (; c + kBlock <= ld; c += kBlock) {  // four independent chains per weight
      V a0 = Zero(), a1 = Zero(), a2 = Zero(), a3 = Zero();
      const double* x = X + c;
      for (int k = 0; k < n; ++k, x += ld) {
        const V wk = Set1(w[k * stride]);
        a0 = Add(a0, Mul(wk, Load(x)));
        a1 = Add(a1, Mul(wk, Load(x + kLanes)));
        a2 = Add(a2, Mul(wk, Load(x + 2 * kLanes)));
        a3 = Add(a3, Mul(wk, Load(x + 3 * kLanes)));
      }
      Store(o + c, a0);
      Store(o + c + kLanes, a1);
      Store(o + c + 2 * kLanes, a2);
      Store(o + c + 3 * kLanes, a3);
    }
    for (; c < ld; c += kLanes) {
      V a = Zero();
      const double* x = X + c;
      for (int k = 0; k < n; ++k, x += ld) a = Add(a, Mul(Set1(w[k * stride]), Load(x)));
      Store(o + c, a);
    }
  }
}
