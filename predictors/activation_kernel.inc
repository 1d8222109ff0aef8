// The activation kernels, written once over a small vector interface that the including file
// defines for its instruction set (SSE2 or AVX2) in an anonymous namespace:
//   V, kLanes, Load, Store, Set1, Add, Sub, Mul, Div, Min, Max, Floor, Pow2 (2^e for integral e
//   in [-1022, 1023], exact).
// Every step follows Eigen 3.4's pexp_double operation for operation (pmadd is a multiply then
// an add without fusing, as Eigen's generic pmadd is without FMA), so each lane gives the bits
// Eigen's SSE2 packet gives.

// Eigen's pexp_double with a two-step exact scaling by 2^fx.
inline V ExpLikeEigen(V x0) {
  V x = Max(Min(x0, Set1(709.784)), Set1(-709.784));
  V fx = Add(Mul(Set1(1.4426950408889634073599), x), Set1(0.5));
  fx = Floor(fx);
  const V tmp = Mul(fx, Set1(0.693145751953125));
  const V z = Mul(fx, Set1(1.42860682030941723212e-6));
  x = Sub(x, tmp);
  x = Sub(x, z);
  const V x2 = Mul(x, x);
  V px = Set1(1.26177193074810590878e-4);
  px = Add(Mul(px, x2), Set1(3.02994407707441961300e-2));
  px = Add(Mul(px, x2), Set1(9.99999999999999999910e-1));
  px = Mul(px, x);
  V qx = Set1(3.00198505138664455042e-6);
  qx = Add(Mul(qx, x2), Set1(2.52448340349684104192e-3));
  qx = Add(Mul(qx, x2), Set1(2.27265548208155028766e-1));
  qx = Add(Mul(qx, x2), Set1(2.00000000000000000009e0));
  x = Div(px, Sub(qx, px));
  x = Add(Mul(Set1(2.0), x), Set1(1.0));
  // x * 2^fx for fx in [-1024, 1024]: two exact multiplications by 2^e1 and 2^(fx - e1).
  const V e1 = Floor(Mul(fx, Set1(0.5)));
  const V scaled = Mul(Mul(x, Pow2(e1)), Pow2(Sub(fx, e1)));
  return Max(scaled, x0);
}

inline void TanhPairs(const double* pre, double* post, double* slope, std::size_t n) {
  for (std::size_t i = 0; i + kLanes <= n; i += kLanes) {
    const V e = ExpLikeEigen(Mul(Set1(2.0), Load(pre + i)));
    const V p = Sub(Set1(1.0), Div(Set1(2.0), Add(e, Set1(1.0))));
    Store(post + i, p);
    if (slope) Store(slope + i, Sub(Set1(1.0), Mul(p, p)));
  }
}

inline void SiluPairs(const double* pre, double* post, double* slope, std::size_t n) {
  for (std::size_t i = 0; i + kLanes <= n; i += kLanes) {
    const V a = Load(pre + i);
    const V s = Div(Set1(1.0), Add(Set1(1.0), ExpLikeEigen(Sub(Set1(0.0), a))));
    Store(post + i, Mul(a, s));
    if (slope) Store(slope + i, Mul(s, Add(Set1(1.0), Mul(a, Sub(Set1(1.0), s)))));
  }
}
