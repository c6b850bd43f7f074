// sin and cos for the small angles of spring deflections, without a libm call.
//
// One idea: the deflections of the actuators stay within +-0.6 rad (MACCEPA) and
// 2 phi within +-0.5 rad (AwAS), where the Taylor series converges so fast that a
// degree-15/16 polynomial is exact to double precision (remainder < 5e-17 for
// |x| <= pi/4). That is a few multiply-adds instead of glibc's general sincos (about a
// third of the cost of a whole MPC knot). Larger |x| falls back to std::sin / std::cos.
#pragma once

#include <cmath>

namespace sotvsa::vsa {
// Internal linkage: the lockstep kernel instantiates these once per instruction set
// (lanes.hpp).
namespace {

// The series alone, for |x| <= pi/4 (no range check): T is double or a lane type of the
// lockstep kernel (lanes.hpp), which checks the range of its lanes itself.
template <class T>
[[gnu::always_inline]] inline void sincos_series(T x, T& s, T& c) {
  // Estrin's scheme rather than Horner's: the same terms, summed as a tree of
  // independent multiply-adds (depth 4 instead of 9), because the MPC's rollout waits on
  // this latency once per knot.
  const T z = x * x, z2 = z * z, z4 = z2 * z2;
  // sin x = x (1 - z/3! + z^2/5! - ... - z^7/15!).
  const T s01 = 1.0 - z * (1.0 / 6), s23 = 1.0 / 120 - z * (1.0 / 5040);
  const T s45 = 1.0 / 362880 - z * (1.0 / 39916800), s67 = 1.0 / 6227020800 - z * (1.0 / 1307674368000);
  s = x * ((s01 + z2 * s23) + z4 * (s45 + z2 * s67));
  // cos x = 1 - z/2! + z^2/4! - ... + z^8/16!.
  const T c01 = 1.0 - z * 0.5, c23 = 1.0 / 24 - z * (1.0 / 720);
  const T c45 = 1.0 / 40320 - z * (1.0 / 3628800), c67 = 1.0 / 479001600 - z * (1.0 / 87178291200);
  c = (c01 + z2 * c23) + z4 * ((c45 + z2 * c67) + z4 * (1.0 / 20922789888000));
}

inline constexpr double kSeriesRange = 0.78539816339744831;  // pi/4

inline void small_angle_sincos(double x, double& s, double& c) {
  if (!(std::abs(x) <= kSeriesRange)) {  // also NaN: let libm propagate it
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  sincos_series(x, s, c);
}

}  // namespace
}  // namespace sotvsa::vsa
