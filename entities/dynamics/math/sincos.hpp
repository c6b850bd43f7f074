// sin and cos of one angle together, fast and accurate to about one ulp, for the joint
// transforms (every revolute joint needs both, every call of every algorithm).
//
// One idea: glibc's sincos is correctly rounded for any argument but costs ~25 ns here,
// more than half of forward kinematics. Joint angles are small (|q| < a few hundred rad),
// so a short Cody-Waite reduction to r in [-pi/4, pi/4] (n = round(2x/pi), r = x - n pi/2
// with pi/2 split in three parts so that n * part is exact) and two Taylor polynomials
// are enough: the truncation error of the series at |r| = pi/4 is below 1e-19 (sin, to
// r^17) and 3e-18 (cos, to r^16), far under the double rounding of ~1e-16.
// The quadrant n mod 4 then picks (sin, cos) = (s, c), (c, -s), (-s, -c) or (-c, s).

// Beyond |x| = 1e5 (where the reduction would lose digits) it falls back on std::sin/cos.
// sincos_fast_batch does many angles at once, vectorized.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>

namespace sotvsa::dynamics {

namespace detail {

// The reduction and the polynomials alone, branch-free (|x| < 1e5 is the caller's), so
// that a loop over many angles vectorizes.
inline void sincos_reduced(double x, double& s, double& c) {
  // pi/2 = P1 + P2 + P3 (to 1e-37), P1 and P2 with 32-bit mantissas so that n * P1 and
  // n * P2 are exact for |n| < 2^21.
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double P1 = 1.5707963267341256e+00;
  constexpr double P2 = 6.077100506303966e-11;
  constexpr double P3 = 2.0222662487959506e-21;
  // Round to nearest by adding and removing 1.5 * 2^52 (baseline x86-64 has no rounding
  // instruction, and nearbyint would be a library call).
  constexpr double kRound = 6755399441055744.0;
  const double t = x * kTwoOverPi + kRound;
  const double n = t - kRound;
  // The low mantissa bits of t hold n in two's complement, so n mod 4 is read from them
  // without a conversion.
  const std::uint64_t k = std::bit_cast<std::uint64_t>(t) & 3;
  const double r = ((x - n * P1) - n * P2) - n * P3;
  const double r2 = r * r;
  // sin r = r (1 - r^2/3! + r^4/5! - ...), to r^17; cos r = 1 - r^2/2! + ..., to r^16.
  const double sp =
      1.0 + r2 * (-1.0 / 6 + r2 * (1.0 / 120 + r2 * (-1.0 / 5040 + r2 * (1.0 / 362880 +
      r2 * (-1.0 / 39916800 + r2 * (1.0 / 6227020800.0 + r2 * (-1.0 / 1307674368000.0 +
      r2 * (1.0 / 355687428096000.0))))))));
  const double cp =
      1.0 + r2 * (-0.5 + r2 * (1.0 / 24 + r2 * (-1.0 / 720 + r2 * (1.0 / 40320 +
      r2 * (-1.0 / 3628800 + r2 * (1.0 / 479001600 + r2 * (-1.0 / 87178291200.0 +
      r2 * (1.0 / 20922789888000.0))))))));
  const double sr = r * sp;
  // Quadrant k: (sin, cos) = (sr, cp), (cp, -sr), (-sr, -cp), (-cp, sr). Selected with bit
  // operations, not a branch: random angles would mispredict a switch most of the time.
  const std::uint64_t swap = 0 - (k & 1);  // all ones for odd quadrants
  const std::uint64_t bs = std::bit_cast<std::uint64_t>(sr), bc = std::bit_cast<std::uint64_t>(cp);
  const std::uint64_t s_bits = ((bs & ~swap) | (bc & swap)) ^ ((k & 2) << 62);
  const std::uint64_t c_bits = ((bc & ~swap) | (bs & swap)) ^ (((k + 1) & 2) << 62);
  s = std::bit_cast<double>(s_bits);
  c = std::bit_cast<double>(c_bits);
}

}  // namespace detail

inline void sincos_fast(double x, double& s, double& c) {
  if (!(std::abs(x) < 1e5)) {  // also catches NaN
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  detail::sincos_reduced(x, s, c);
}

// s[i], c[i] = sin x[i], cos x[i] for i < n, the same values as sincos_fast. The main loop
// has no branch and vectorizes (2 angles per instruction by default, 8 with AVX-512);
// the rare angles beyond 1e5 (or NaN) are redone after it.
inline void sincos_fast_batch(const double* __restrict x, double* __restrict s,
                              double* __restrict c, int n) {
  for (int i = 0; i < n; ++i) detail::sincos_reduced(x[i], s[i], c[i]);
  for (int i = 0; i < n; ++i)
    if (!(std::abs(x[i]) < 1e5)) [[unlikely]] {
      s[i] = std::sin(x[i]);
      c[i] = std::cos(x[i]);
    }
}

}  // namespace sotvsa::dynamics
