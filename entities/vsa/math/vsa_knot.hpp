// The VSA problem at one knot (vsa_problem.hpp says what each term is for): dynamics,
// running and terminal costs and their Gauss-Newton derivatives, written once for double
// (VsaProblem, one joint) and for lanes (the lockstep kernel, four joints), as
// spring_laws.hpp and barrier.hpp are.
//
// One idea: a per-joint branch is a condition `c`; `c ? a : b` selects per lane, and
// ocp::MaskOps<T>::any(c) skips work no lane needs (for double: the branch itself). So each
// term has one source, and the scalar and lockstep solvers compute the same numbers in
// the same order (a skipped term adds an exact 0 where the other computes it).
//
//   KnotParams<T> p;  ... fill the weights, references, bounds ...; complete(p);
//   const T barrier = state_barrier(p, x);           // x: T[4], u: T[2]
//   const T cost = state_cost_from_maps(p, t, x, maps, barrier, p.w_tau, p.w_k) + control_cost(p, u);
//   running_derivatives(p, t, x, u, maps, d);        // d: KnotRunning<T>
//
// The spring law (KnotMaps: tau, K and their gradients at x) is evaluated by the caller:
// the scalar problem through its ActuatorModel, the kernel through spring_laws.hpp.
// Eigen-free, include-free, its functions with internal linkage (lanes.hpp says why).
#pragma once

#include "vsa/math/barrier.hpp"
#include "ocp/scalar_ops.hpp"

namespace sotvsa::vsa::knot {

// The weights, references, bounds and barrier margins of one solve (vsa_problem.hpp).
template <class T>
struct KnotParams {
  T w_tau, w_T, w_k, w_kT, q[2], v[2], w_r, n, x2nom, w_b;
  T tw_tau, tw_T, tw_k, tw_kT, tq[2], tv[2], tw_r, tn;  // twice the weights (complete())
  T tau_ref, tau_step, tau_rate, k_ref, k_step;  // K*_t = k_ref + k_step t, as tau*_t
  T smin[4], smax[4], cmin[2], cmax[2], stop_min[2], stop_max[2];
  T seps[4], sfmin[4], sfmax[4], ceps[2], cfmin[2], cfmax[2];
  T sie2[4], cie2[2];             // 1 / eps^2 (complete())
  T csm[2], cmid[2], cih[2];      // the acceleration barriers' smooth parts
  T brake[2], fallback[2];        // braking barrier's and fallback law's accelerations
  T ib2[2];                       // 1 / (2 brake) (complete(); 0 where brake is 0)
  // Whether some lane has a stiffness weight, an x1' penalty, a smooth part on control
  // j's barrier (complete()): where none has, the term adds exact zeros and is skipped.
  bool stiffness_tracked, x1_rate_weighted, smooth[2];
};

// tau, K = d tau / d x1 and their gradients in (x1, x2) at a knot (SpringMaps at
// Gauss-Newton order).
template <class T>
struct KnotMaps {
  T torque, stiffness, gt0, gt1, gk0, gk1;
};

// Running-cost derivatives with the problem's structure: lux = 0, luu diagonal, lxx
// without position-velocity coupling (l00 l01 l11: positions; l22 l23 l33: velocities).
template <class T>
struct KnotRunning {
  T lx[4];
  T l00, l01, l11, l22, l23, l33;
  T lu[2], luu[2];
};
template <class T>
struct KnotTerminal {
  T lx[4];
  T lxx[4][4];
};

// The functions have internal linkage (the types need none: they emit no code).
namespace {

constexpr double kInf = __builtin_inf();

// The derived fields: twice the weights (the derivatives' first factors), 1 / eps^2, and
// which optional terms some lane has.
template <class T>
inline void complete(KnotParams<T>& p) {
  using Ops = ocp::MaskOps<T>;
  for (int i = 0; i < 4; ++i) p.sie2[i] = 1.0 / (p.seps[i] * p.seps[i]);
  for (int j = 0; j < 2; ++j) p.cie2[j] = 1.0 / (p.ceps[j] * p.ceps[j]);
  for (int j = 0; j < 2; ++j) p.ib2[j] = p.brake[j] > 0.0 ? 1.0 / (2.0 * p.brake[j]) : T{};
  p.tw_tau = 2.0 * p.w_tau;
  p.tw_T = 2.0 * p.w_T;
  p.tw_k = 2.0 * p.w_k;
  p.tw_kT = 2.0 * p.w_kT;
  p.tw_r = 2.0 * p.w_r;
  p.tn = 2.0 * p.n;
  for (int j = 0; j < 2; ++j) {
    p.tq[j] = 2.0 * p.q[j];
    p.tv[j] = 2.0 * p.v[j];
  }
  p.stiffness_tracked = Ops::any((p.w_k != 0.0) | (p.w_kT != 0.0));
  p.x1_rate_weighted = Ops::any(p.v[0] != 0.0);
  for (int j = 0; j < 2; ++j) p.smooth[j] = Ops::any(p.csm[j] != 0.0);
}

// x+ = A x + B u of the double integrator: h = dt, c = dt^2 / 2.
template <class T>
[[gnu::always_inline]] inline void dynamics(double h, double c, const T* x, const T* u, T* next) {
  for (int i = 0; i < 2; ++i) {
    next[i] = x[i] + h * x[2 + i] + c * u[i];
    next[2 + i] = x[2 + i] + h * u[i];
  }
}

// The braking law of the fallback guess: each rate to 0 within +-p.fallback.
template <class T>
[[gnu::always_inline]] inline void fallback_control(const KnotParams<T>& p, double h, const T* x, T* u) {
  for (int j = 0; j < 2; ++j) {
    const T a = p.fallback[j];
    const T stop = -x[2 + j] / h;
    u[j] = stop > a ? a : (stop < -a ? -a : stop);
  }
}

template <class T>
[[gnu::always_inline]] inline auto state_inside(const KnotParams<T>& p, const T* x) {
  auto in = (x[0] > p.sfmin[0]) & (x[0] < p.sfmax[0]);
  for (int i = 1; i < 4; ++i) in = in & (x[i] > p.sfmin[i]) & (x[i] < p.sfmax[i]);
  return in;
}
template <class T>
[[gnu::always_inline]] inline auto control_inside(const KnotParams<T>& p, const T* u) {
  return (u[0] > p.cfmin[0]) & (u[0] < p.cfmax[0]) & (u[1] > p.cfmin[1]) & (u[1] < p.cfmax[1]);
}
template <class T>
[[gnu::always_inline]] inline BarrierTerms<T> state_box_barrier(const KnotParams<T>& p, const T* x, int i) {
  return near_box_barrier(x[i], p.smin[i], p.smax[i], p.seps[i], p.sie2[i], p.sfmin[i], p.sfmax[i]);
}
template <class T>
[[gnu::always_inline]] inline BarrierTerms<T> control_box_barrier(const KnotParams<T>& p, const T* u, int j) {
  return near_box_barrier(u[j], p.cmin[j], p.cmax[j], p.ceps[j], p.cie2[j], p.cfmin[j], p.cfmax[j]);
}
template <class T>
[[gnu::always_inline]] inline BarrierTerms<T> control_smooth_barrier(const KnotParams<T>& p, const T* u, int j) {
  return smooth_barrier_part(u[j], p.cmid[j], p.cih[j], p.csm[j]);
}

// Where coordinate i (x1 or x2) stops if braked now at p.brake[i]: `up` moving up, `down`
// moving down (the position itself on the other side).
template <class T>
[[gnu::always_inline]] inline void stop_points(const KnotParams<T>& p, const T* x, int i, T& up, T& down) {
  const T v = x[2 + i];
  const T v_up = v > 0.0 ? v : T{};
  const T v_down = v < 0.0 ? -v : T{};
  up = x[i] + v_up * v_up * p.ib2[i];
  down = x[i] - v_down * v_down * p.ib2[i];
}
// Whether both stopping points are inside their free zones (or no braking is assumed).
template <class T>
[[gnu::always_inline]] inline auto stops_inside(const KnotParams<T>& p, const T* x) {
  T up, down;
  stop_points(p, x, 0, up, down);
  auto in = (p.brake[0] <= 0.0) | ((up < p.stop_max[0] - p.seps[0]) & (down > p.stop_min[0] + p.seps[0]));
  stop_points(p, x, 1, up, down);
  return in & ((p.brake[1] <= 0.0) | ((up < p.stop_max[1] - p.seps[1]) & (down > p.stop_min[1] + p.seps[1])));
}

// The braking barrier, at every knot: the barrier of the points where x1 and x2 stop if
// braked now at p.brake. Its value (unweighted); with lx and diag given, its gradient
// and the diagonal of its Gauss-Newton Hessian, weighted by p.w_b, are added to them, and
// with cross given the (x_i, v_i) entries of that Hessian (the terminal's full lxx; the
// running terms keep no position-velocity coupling).
template <class T>
[[gnu::always_inline]] inline T braking_barrier(const KnotParams<T>& p, const T* x, T* lx = nullptr,
                                                T* diag = nullptr, T* cross = nullptr) {
  using Ops = ocp::MaskOps<T>;
  T total{};
  for (int i = 0; i < 2; ++i) {
    const auto braking = p.brake[i] > 0.0;
    if (!Ops::any(braking)) continue;
    T stop_up, stop_down;
    stop_points(p, x, i, stop_up, stop_down);
    const T v = x[2 + i];
    for (int side = 0; side < 2; ++side) {
      const bool up = side == 0;
      const T stop = up ? stop_up : stop_down;
      const auto near = braking & (up ? !(stop < p.stop_max[i] - p.seps[i]) : !(stop > p.stop_min[i] + p.seps[i]));
      if (!Ops::any(near)) continue;
      const BarrierTerms<T> b = barrier_terms(up ? p.stop_max[i] - stop : stop - p.stop_min[i], p.seps[i], p.sie2[i]);
      total += near ? b.value : T{};
      if (lx == nullptr) continue;
      // d stop / d (x_i, v_i) = (1, |v| / a) on the moving side (0 on the other): the stop
      // moves the way the rate pushes it on both sides (stop_down = x - v^2 / 2a, v < 0).
      const auto use = near & Ops::finite(b.value);
      const T slope = p.w_b * (up ? -b.first : b.first);
      const T speed = up ? (v > 0.0 ? v : T{}) : (v < 0.0 ? -v : T{});
      const T jv = 2.0 * speed * p.ib2[i];
      const T second = p.w_b * b.second;
      lx[i] += use ? slope : T{};
      lx[2 + i] += use ? slope * jv : T{};
      diag[i] += use ? second : T{};
      diag[2 + i] += use ? second * jv * jv : T{};
      if (cross != nullptr) cross[i] += use ? second * jv : T{};
    }
  }
  return total;
}

// The barrier of the state bounds and of the braking points (unweighted); 0 inside every
// free zone (the common case).
template <class T>
[[gnu::always_inline]] inline T state_barrier(const KnotParams<T>& p, const T* x) {
  if (ocp::MaskOps<T>::all(state_inside(p, x) & stops_inside(p, x))) [[likely]] return T{};
  T total{};
  for (int i = 0; i < 4; ++i) total += state_box_barrier(p, x, i).value;
  return total + braking_barrier(p, x);
}

// The state terms of the cost at knot t from the model's maps there, +inf where the
// barrier is. w_tau, w_k: the running or terminal weights.
template <class T>
[[gnu::always_inline]] inline T state_cost_from_maps(const KnotParams<T>& p, int t, const T* x, const KnotMaps<T>& m,
                                                     T barrier, T w_tau, T w_k) {
  const T e_tau = m.torque - (p.tau_ref + p.tau_step * static_cast<double>(t));
  const T dx2 = x[1] - p.x2nom;
  T cost = w_tau * e_tau * e_tau;
  if (p.x1_rate_weighted) cost += p.v[0] * x[2] * x[2];
  cost += p.v[1] * x[3] * x[3];
  cost += p.n * dx2 * dx2;
  cost += p.w_b * barrier;
  // A zero weight skips its term (0 * inf would be NaN).
  if (p.stiffness_tracked) {
    const T e_k = m.stiffness - (p.k_ref + p.k_step * static_cast<double>(t));
    cost += (w_k != 0.0) ? w_k * e_k * e_k : T{};
  }
  const T e_rate = (m.gt0 * x[2] + m.gt1 * x[3]) - p.tau_rate;
  cost += (p.w_r != 0.0) ? p.w_r * e_rate * e_rate : T{};
  return (barrier < kInf) ? cost : T{} + kInf;
}

// Control effort, the acceleration barriers' smooth parts, then their C^2 barriers.
template <class T>
[[gnu::always_inline]] inline T control_cost(const KnotParams<T>& p, const T* u) {
  T barrier{};
  for (int j = 0; j < 2; ++j) {
    if (p.smooth[j]) barrier += control_smooth_barrier(p, u, j).value;
  }
  if (!ocp::MaskOps<T>::all(control_inside(p, u))) [[unlikely]] {
    for (int j = 0; j < 2; ++j) barrier += control_box_barrier(p, u, j).value;
  }
  return p.q[0] * u[0] * u[0] + p.q[1] * u[1] * u[1] + p.w_b * barrier;
}

// The terminal cost at knot t (the horizon) from the maps there, given its state barrier.
template <class T>
[[gnu::always_inline]] inline T terminal_cost_from_maps(const KnotParams<T>& p, int t, const T* x,
                                                        const KnotMaps<T>& m, T barrier) {
  return state_cost_from_maps(p, t, x, m, barrier, p.w_T, p.w_kT);
}

// No second-order term of the model (Gauss-Newton).
struct NoModelHessian {
  template <class T>
  void operator()(T, T, T&, T&, T&) const {}
};

// The state terms' gradient lx and Hessian (h11 h12 h22: positions, l22 l23 l33:
// velocities; diag: the barrier's diagonal, apart) at knot t. tw_tau, tw_k: twice the
// torque and stiffness weights. newton(g_tau, g_k, h11, h12, h22) may add the residuals
// times the model's second derivatives (the scalar problem's full Newton option).
template <class T, class Newton = NoModelHessian>
[[gnu::always_inline]] inline void state_derivatives(const KnotParams<T>& p, int t, const T* x, const KnotMaps<T>& m,
                                                     T tw_tau, T tw_k, T* lx, T& h11, T& h12, T& h22, T& l22,
                                                     T& l23, T& l33, T* diag, Newton newton = {},
                                                     T* cross = nullptr) {
  const T g_tau = tw_tau * (m.torque - (p.tau_ref + p.tau_step * static_cast<double>(t)));
  const T gx1 = m.gt0, gx2 = m.gt1;
  // Gauss-Newton: 2 w grad tau grad tau^T (+ the same for K).
  h11 = tw_tau * gx1 * gx1;
  h12 = tw_tau * gx1 * gx2;
  h22 = tw_tau * gx2 * gx2;
  lx[0] = g_tau * gx1;
  lx[1] = g_tau * gx2 + p.tn * (x[1] - p.x2nom);
  lx[2] = p.x1_rate_weighted ? p.tv[0] * x[2] : T{};
  lx[3] = p.tv[1] * x[3];
  T g_k{};
  if (p.stiffness_tracked) {
    g_k = tw_k * (m.stiffness - (p.k_ref + p.k_step * static_cast<double>(t)));
    lx[0] += g_k * m.gk0;
    lx[1] += g_k * m.gk1;
    h11 += tw_k * m.gk0 * m.gk0;
    h12 += tw_k * m.gk0 * m.gk1;
    h22 += tw_k * m.gk1 * m.gk1;
  }
  newton(g_tau, g_k, h11, h12, h22);
  h22 += p.tn;
  l22 = p.tv[0];
  l33 = p.tv[1];
  // The torque-rate error, Gauss-Newton in the velocities only.
  const T tw = p.tw_r;
  const T e_rate = gx1 * x[2] + gx2 * x[3] - p.tau_rate;
  lx[2] += tw * e_rate * gx1;
  lx[3] += tw * e_rate * gx2;
  l22 += tw * gx1 * gx1;
  l23 = tw * gx1 * gx2;
  l33 += tw * gx2 * gx2;
  for (int i = 0; i < 4; ++i) diag[i] = T{};
  if (!ocp::MaskOps<T>::all(state_inside(p, x) & stops_inside(p, x))) [[unlikely]] {
    for (int i = 0; i < 4; ++i) {
      const BarrierTerms<T> b = state_box_barrier(p, x, i);
      lx[i] += p.w_b * b.first;
      diag[i] = p.w_b * b.second;
    }
    braking_barrier(p, x, lx, diag, cross);
  }
}

// The running cost's derivatives at knot t.
template <class T, class Newton = NoModelHessian>
[[gnu::always_inline]] inline void running_derivatives(const KnotParams<T>& p, int t, const T* x, const T* u,
                                                       const KnotMaps<T>& m, KnotRunning<T>& d, Newton newton = {}) {
  T diag[4];
  state_derivatives(p, t, x, m, p.tw_tau, p.tw_k, d.lx, d.l00, d.l01, d.l11, d.l22, d.l23, d.l33, diag, newton);
  d.l00 += diag[0];
  d.l11 += diag[1];
  d.l22 += diag[2];
  d.l33 += diag[3];
  for (int j = 0; j < 2; ++j) {
    d.lu[j] = p.tq[j] * u[j];
    d.luu[j] = p.tq[j];
  }
  for (int j = 0; j < 2; ++j) {
    if (!p.smooth[j]) continue;
    const BarrierTerms<T> s = control_smooth_barrier(p, u, j);
    d.lu[j] += p.w_b * s.first;
    d.luu[j] += p.w_b * s.second;
  }
  if (!ocp::MaskOps<T>::all(control_inside(p, u))) [[unlikely]] {
    for (int j = 0; j < 2; ++j) {
      const BarrierTerms<T> b = control_box_barrier(p, u, j);
      d.lu[j] += p.w_b * b.first;
      d.luu[j] += p.w_b * b.second;
    }
  }
}

// The terminal cost's derivatives at knot t (the horizon), the braking barrier's
// position-velocity coupling included.
template <class T, class Newton = NoModelHessian>
[[gnu::always_inline]] inline void terminal_derivatives(const KnotParams<T>& p, int t, const T* x,
                                                        const KnotMaps<T>& m, KnotTerminal<T>& d, Newton newton = {}) {
  T h11, h12, h22, l22, l23, l33, diag[4], cross[2] = {T{}, T{}};
  state_derivatives(p, t, x, m, p.tw_T, p.tw_kT, d.lx, h11, h12, h22, l22, l23, l33, diag, newton, cross);
  for (auto& row : d.lxx) for (auto& e : row) e = T{};
  d.lxx[0][0] = h11 + diag[0];
  d.lxx[0][1] = d.lxx[1][0] = h12;
  d.lxx[1][1] = h22 + diag[1];
  d.lxx[2][2] = l22 + diag[2];
  d.lxx[2][3] = d.lxx[3][2] = l23;
  d.lxx[3][3] = l33 + diag[3];
  for (int i = 0; i < 2; ++i) d.lxx[i][2 + i] = d.lxx[2 + i][i] = cross[i];
}

}  // namespace
}  // namespace sotvsa::vsa::knot
