// The joint-limit barrier of the MPC cost (paper §IV-C): positive, twice differentiable,
// 0 at eps (and beyond) from a limit, +inf at the limit.
//
// One idea: with d the distance to the limit,
//     b(d) = (eps - d)^3 / (eps^2 d)           for 0 < d < eps,   0 for d >= eps,
// whose numerator vanishes with its first two derivatives at d = eps (so b is C^2 there)
// and whose 1/d blows up at the limit. Its second derivative 2 (eps^3 - d^3) / (eps^2 d^3)
// is >= 0: b is convex, so its Hessian adds to a Gauss-Newton Hessian without breaking
// positive definiteness. d <= 0 (at or past the limit) gives +inf: the DDP line search
// rejects such a rollout.
#pragma once

#include "vsa/math/smooth_barrier.hpp"

#include <limits>

namespace sotvsa::vsa {

struct BarrierValue {
  double value = 0.0;
  double first = 0.0;   // d b / d s
  double second = 0.0;  // d^2 b / d s^2
};

// b(d) and its derivatives with respect to d.
inline BarrierValue barrier_of_distance(double d, double eps) {
  BarrierValue b;
  if (d >= eps) return b;
  if (!(d > 0.0)) {
    b.value = std::numeric_limits<double>::infinity();
    return b;
  }
  const double gap = eps - d;
  const double inv_e2 = 1.0 / (eps * eps);
  const double inv_d = 1.0 / d;
  b.value = gap * gap * gap * inv_e2 * inv_d;
  b.first = -gap * gap * (eps + 2.0 * d) * inv_e2 * inv_d * inv_d;
  b.second = 2.0 * (eps * eps * eps - d * d * d) * inv_e2 * inv_d * inv_d * inv_d;
  return b;
}

// Barrier of a coordinate s in [lo, hi] (both sides), derivatives with respect to s.
// A non-finite bound contributes nothing.
inline BarrierValue box_barrier(double s, double lo, double hi, double eps) {
  BarrierValue total;
  if (lo > -std::numeric_limits<double>::infinity()) {
    const BarrierValue b = barrier_of_distance(s - lo, eps);
    total.value += b.value;
    total.first += b.first;
    total.second += b.second;
  }
  if (hi < std::numeric_limits<double>::infinity()) {
    const BarrierValue b = barrier_of_distance(hi - s, eps);
    total.value += b.value;
    total.first -= b.first;
    total.second += b.second;
  }
  return total;
}

// The smooth part of the acceleration barrier, derivatives with respect to u:
//     s(u) = c (x^2 + x^4 + x^6 + x^8),   x = (u - mid) * inv_half
// (the acceleration scaled to [-1, 1] over its range): the first four terms of
// c x^2 / (1 - x^2), without its division (the lockstep kernel evaluates it at every knot
// of every rollout). It adds to the C^2 barrier above, which keeps the +inf at the limits.
//
// Why (VsaProblem): the C^2 barrier is exactly flat where it starts, with zero value,
// slope and curvature at eps from the limit. An optimal acceleration just past that onset
// (a reference step pulling a motor into its barrier) then sits where the cost is locally
// cubic, and Newton converges there only linearly, halving its step per iteration (up to
// the iteration cap). This term is never flat: its curvature
// c (2 + 12 x^2 + 30 x^4 + 56 x^6) inv_half^2 is positive everywhere and grows toward the
// limits (12.8 c inv_half^2 at the default onset, |x| = 0.6), while its value stays small
// (c x^2 near the middle).
// (Internal linkage, as the smooth_barrier_terms it calls.)
namespace {
inline BarrierValue smooth_barrier_part(double u, double mid, double inv_half, double c) {
  BarrierValue b;
  smooth_barrier_terms(u, mid, inv_half, c, b.value, b.first, b.second);
  return b;
}
}  // namespace

}  // namespace sotvsa::vsa
