// The DDP backward pass of a 4 x 2 double integrator, plain or Levenberg-Marquardt
// regularised, written once for double (DdpSolver, any problem declaring
// double_integrator) and for lanes (the lockstep kernel's VSA problem).
//
// One idea: with A = [I hI; 0 I], B = [cI; hI] (c = h^2 / 2) the products of the Riccati
// recursion reduce to 2 x 2 blocks, and V = [P R; R^T S] (P, S symmetric), Vx = (a, b)
// stay in 13 registers across knots; symmetry is used throughout, and Quu K = -Qux gives
// dv2 = -dv1 / 2 for free. A knot's derivatives are read through a view (below); a view
// without coupling terms (lux = 0, luu diagonal, lxx block-diagonal: the VSA problem's
// structure) skips their additions, which would otherwise each cost an add per entry.
//
// Regularised (mu > 0): the gains from Quu + mu I, the value from the unregularised Quu
// (Tassa, Erez, Todorov 2012). Since (Quu + mu I) K = -Qux, that value update is the
// plain one less mu K^T K (and mu K^T k for Vx): four multiply-adds per entry more.
//
//   PassValue<T> v;
//   const auto ok = double_integrator_pass<T>(horizon, h, c, vx, vxx, knot, scale, store, v);
//   const auto ok = regularised_double_integrator_pass<T>(mu, horizon, ...);  // the same after mu
//   // knot(t): a view with lx(i), lu(j), luu0(), luu1(), lxx00(), l01(), lxx11(),
//   //   lxx22(), l23(), lxx33() (l01, l23: the symmetric parts), and if kCoupled,
//   //   luu01() (symmetric part), lux(a, j), lpv(i, j) (lxx's position-velocity block)
//   // store(t, k0, k1, K row 0 (4), K row 1 (4)) keeps the gains
//
// Eigen-free, include-free, its functions with internal linkage (vsa/math/lanes.hpp says why). test_vsa_ddp
// checks the double pass against the generic one (and so against a dense LQR).
#pragma once

#include "ocp/scalar_ops.hpp"

namespace sotvsa::ocp {

// V at the first knot, the expected decrease's terms (dv1 = sum k.qu, dv2 = sum
// k^T Quu k / 2: -dv1 / 2 without regularisation), and the pass's statistics.
template <class T>
struct PassValue {
  T vx[4];
  T vxx[4][4];
  T dv1, dv2, gradient, step;
};

// The functions have internal linkage (the types need none: they emit no code).
namespace {

// coupled + rest where the view has coupling terms, rest alone where they are 0.
template <bool kCoupled, class T>
[[gnu::always_inline]] inline T with(T coupled, T rest) {
  if constexpr (kCoupled) return coupled + rest; else return rest;
}
template <bool kCoupled, class T>
[[gnu::always_inline]] inline T less(T value, T coupled) {
  if constexpr (kCoupled) return value - coupled; else return value;
}

// Returns where it went through (for double a bool, which stops at the first knot whose
// Quu is not positive definite; for lanes a mask): Quu positive definite at every knot
// and everything finite. v is written where it went through (every lane for lanes).
template <bool kRegularised, class T, class Knot, class Store>
[[gnu::always_inline]] inline auto riccati_double_integrator(T mu, int horizon, double h, double c, const T* vx,
                                                             const T (*vxx)[4], Knot knot, const T* inverse_scale,
                                                             Store store, PassValue<T>& out) {
  using Ops = MaskOps<T>;
  using View = decltype(knot(0));
  constexpr bool C = View::kCoupled;
  const double cc = c * c, ch = c * h, hh = h * h;
  const T scale0 = inverse_scale[0], scale1 = inverse_scale[1];
  T p00 = vxx[0][0], p01 = vxx[0][1], p11 = vxx[1][1];
  T r00 = vxx[0][2], r01 = vxx[0][3], r10 = vxx[1][2], r11 = vxx[1][3];
  T s00 = vxx[2][2], s01 = vxx[2][3], s11 = vxx[3][3];
  T a0 = vx[0], a1 = vx[1], b0 = vx[2], b1 = vx[3];
  T dv1{}, mu_kk{}, gradient{}, step{};  // mu_kk: sum of mu |k|^2 (dv2's regularised part)
  auto ok = T{} == T{};
  for (int t = horizon - 1; t >= 0; --t) {
    // (Computing each knot's derivatives here instead, where they are used, measured
    // 15 % slower per iteration: the loop then spills more than it overlaps.)
    const View d = knot(t);
    // Quu = luu + B^T V B (symmetric).
    const T rs00 = 2.0 * r00, rs01 = r01 + r10, rs11 = 2.0 * r11;
    const T u00 = d.luu0() + cc * p00 + ch * rs00 + hh * s00;
    const T u01 = with<C>(d.luu01(), cc * p01) + ch * rs01 + hh * s01;
    const T u11 = d.luu1() + cc * p11 + ch * rs11 + hh * s11;
    // Qux = lux + B^T V A = [Qup Quv]: Qup = cP + hR^T, Quv = h Qup + cR + hS.
    const T up00 = with<C>(d.lux(0, 0), c * p00) + h * r00, up01 = with<C>(d.lux(0, 1), c * p01) + h * r10;
    const T up10 = with<C>(d.lux(1, 0), c * p01) + h * r01, up11 = with<C>(d.lux(1, 1), c * p11) + h * r11;
    const T uv00 = with<C>(d.lux(0, 2), h * less<C>(up00, d.lux(0, 0))) + c * r00 + h * s00;
    const T uv01 = with<C>(d.lux(0, 3), h * less<C>(up01, d.lux(0, 1))) + c * r01 + h * s01;
    const T uv10 = with<C>(d.lux(1, 2), h * less<C>(up10, d.lux(1, 0))) + c * r10 + h * s01;
    const T uv11 = with<C>(d.lux(1, 3), h * less<C>(up11, d.lux(1, 1))) + c * r11 + h * s11;
    // qu, and -(Quu + mu I)^-1 in closed form (Sylvester: g00 > 0, det > 0).
    const T qu0 = d.lu(0) + c * a0 + h * b0, qu1 = d.lu(1) + c * a1 + h * b1;
    T g00 = u00, g11 = u11;
    if constexpr (kRegularised) g00 = u00 + mu, g11 = u11 + mu;
    const T det = g00 * g11 - u01 * u01;
    ok = ok & (g00 > 0.0) & (det > 1e-300);
    if constexpr (Ops::kScalar) {
      if (!ok) return ok;
    }
    const T n = -1.0 / det;
    const T m00 = g11 * n, m01 = -u01 * n, m11 = g00 * n;
    const T k0 = m00 * qu0 + m01 * qu1, k1 = m01 * qu0 + m11 * qu1;
    const T kp00 = m00 * up00 + m01 * up10, kp01 = m00 * up01 + m01 * up11;
    const T kp10 = m01 * up00 + m11 * up10, kp11 = m01 * up01 + m11 * up11;
    const T kv00 = m00 * uv00 + m01 * uv10, kv01 = m00 * uv01 + m01 * uv11;
    const T kv10 = m01 * uv00 + m11 * uv10, kv11 = m01 * uv01 + m11 * uv11;
    store(t, k0, k1, kp00, kp01, kv00, kv01, kp10, kp11, kv10, kv11);
    dv1 += k0 * qu0 + k1 * qu1;
    gradient = Ops::max(gradient, Ops::max(Ops::abs(qu0), Ops::abs(qu1)));
    step = Ops::max(step, Ops::max(Ops::abs(k0) * scale0, Ops::abs(k1) * scale1));
    // Vx <- Qx + Qux^T k with Qx = lx + A^T Vx = (lp + a, lv + h a + b).
    const T qp0 = d.lx(0) + a0, qp1 = d.lx(1) + a1;
    const T qv0 = d.lx(2) + h * a0 + b0, qv1 = d.lx(3) + h * a1 + b1;
    a0 = qp0 + up00 * k0 + up10 * k1;
    a1 = qp1 + up01 * k0 + up11 * k1;
    b0 = qv0 + uv00 * k0 + uv10 * k1;
    b1 = qv1 + uv01 * k0 + uv11 * k1;
    if constexpr (kRegularised) {  // Vx -= mu K^T k
      a0 -= mu * (kp00 * k0 + kp10 * k1);
      a1 -= mu * (kp01 * k0 + kp11 * k1);
      b0 -= mu * (kv00 * k0 + kv10 * k1);
      b1 -= mu * (kv01 * k0 + kv11 * k1);
      mu_kk += mu * (k0 * k0 + k1 * k1);
    }
    // V <- Qxx + Qux^T K with Qxx = lxx + A^T V A.
    T n00 = d.lxx00() + p00 + up00 * kp00 + up10 * kp10;
    T n01 = d.l01() + p01 + up00 * kp01 + up10 * kp11;
    T n11 = d.lxx11() + p11 + up01 * kp01 + up11 * kp11;
    T q00 = with<C>(d.lpv(0, 2), h * p00) + r00 + up00 * kv00 + up10 * kv10;
    T q01 = with<C>(d.lpv(0, 3), h * p01) + r01 + up00 * kv01 + up10 * kv11;
    T q10 = with<C>(d.lpv(1, 2), h * p01) + r10 + up01 * kv00 + up11 * kv10;
    T q11 = with<C>(d.lpv(1, 3), h * p11) + r11 + up01 * kv01 + up11 * kv11;
    T w00 = d.lxx22() + hh * p00 + h * rs00 + s00 + uv00 * kv00 + uv10 * kv10;
    T w01 = d.l23() + hh * p01 + h * rs01 + s01 + uv00 * kv01 + uv10 * kv11;
    T w11 = d.lxx33() + hh * p11 + h * rs11 + s11 + uv01 * kv01 + uv11 * kv11;
    if constexpr (kRegularised) {  // V -= mu K^T K, K = [Kp Kv]
      n00 -= mu * (kp00 * kp00 + kp10 * kp10);
      n01 -= mu * (kp00 * kp01 + kp10 * kp11);
      n11 -= mu * (kp01 * kp01 + kp11 * kp11);
      q00 -= mu * (kp00 * kv00 + kp10 * kv10);
      q01 -= mu * (kp00 * kv01 + kp10 * kv11);
      q10 -= mu * (kp01 * kv00 + kp11 * kv10);
      q11 -= mu * (kp01 * kv01 + kp11 * kv11);
      w00 -= mu * (kv00 * kv00 + kv10 * kv10);
      w01 -= mu * (kv00 * kv01 + kv10 * kv11);
      w11 -= mu * (kv01 * kv01 + kv11 * kv11);
    }
    p00 = n00, p01 = n01, p11 = n11;
    r00 = q00, r01 = q01, r10 = q10, r11 = q11;
    s00 = w00, s01 = w01, s11 = w11;
  }
  // A non-finite gain anywhere propagates into V and Vx through the updates above.
  ok = ok & Ops::finite(dv1 + a0 + a1 + b0 + b1 + p00 + p01 + p11 + r00 + r01 + r10 + r11 + s00 + s01 + s11);
  if constexpr (Ops::kScalar) {
    if (!ok) return ok;
  }
  out.dv1 = dv1;
  out.dv2 = -0.5 * dv1;  // k^T Quu k = -k.qu - mu |k|^2, summed over the knots
  if constexpr (kRegularised) out.dv2 -= 0.5 * mu_kk;
  out.gradient = gradient;
  out.step = step;
  out.vx[0] = a0, out.vx[1] = a1, out.vx[2] = b0, out.vx[3] = b1;
  const T v[4][4] = {{p00, p01, r00, r01}, {p01, p11, r10, r11}, {r00, r10, s00, s01}, {r01, r11, s01, s11}};
  for (int i = 0; i < 4; ++i) for (int j = 0; j < 4; ++j) out.vxx[i][j] = v[i][j];
  return ok;
}

template <class T, class Knot, class Store>
[[gnu::always_inline]] inline auto double_integrator_pass(int horizon, double h, double c, const T* vx,
                                                          const T (*vxx)[4], Knot knot, const T* inverse_scale,
                                                          Store store, PassValue<T>& out) {
  return riccati_double_integrator<false>(T{}, horizon, h, c, vx, vxx, knot, inverse_scale, store, out);
}

// mu: each lane's own (0 on a lane gives that lane the plain pass's values).
template <class T, class Knot, class Store>
[[gnu::always_inline]] inline auto regularised_double_integrator_pass(T mu, int horizon, double h, double c,
                                                                      const T* vx, const T (*vxx)[4], Knot knot,
                                                                      const T* inverse_scale, Store store,
                                                                      PassValue<T>& out) {
  return riccati_double_integrator<true>(mu, horizon, h, c, vx, vxx, knot, inverse_scale, store, out);
}

}  // namespace
}  // namespace sotvsa::ocp
