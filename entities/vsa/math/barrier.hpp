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

}  // namespace sotvsa::vsa
