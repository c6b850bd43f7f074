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

inline void small_angle_sincos(double x, double& s, double& c) {
  if (!(std::abs(x) <= 0.78539816339744831)) {  // also NaN: let libm propagate it
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  const double z = x * x;
  // sin x = x (1 - z/3! + z^2/5! - ... - z^7/15!), Horner in z.
  s = x * (1.0 + z * (-1.0 / 6 + z * (1.0 / 120 + z * (-1.0 / 5040 + z * (1.0 / 362880 +
          z * (-1.0 / 39916800 + z * (1.0 / 6227020800 + z * (-1.0 / 1307674368000))))))));
  // cos x = 1 - z/2! + z^2/4! - ... + z^8/16!.
  c = 1.0 + z * (-0.5 + z * (1.0 / 24 + z * (-1.0 / 720 + z * (1.0 / 40320 + z * (-1.0 / 3628800 +
          z * (1.0 / 479001600 + z * (-1.0 / 87178291200 + z * (1.0 / 20922789888000))))))));
}

}  // namespace sotvsa::vsa
