// The smooth part of the acceleration barriers, written once for double (barrier.hpp)
// and for the four lanes of the lockstep MPC kernel (vsa_lane_kernel.cpp), so both add
// the same term (why it exists: barrier.hpp, smooth_barrier_part).
//
//     s(u) = c (x^2 + x^4 + x^6 + x^8),   x = (u - mid) * inv_half
//
// Eigen-free and with internal linkage, as spring_laws.hpp (the kernel is compiled once
// per instruction set: lanes.hpp).
#pragma once

namespace sotvsa::vsa {
namespace {

// s and its first two derivatives with respect to u.
template <class T>
[[gnu::always_inline]] inline void smooth_barrier_terms(T u, T mid, T inv_half, T c, T& value, T& first,
                                                        T& second) {
  const T x = (u - mid) * inv_half, x2 = x * x;
  value = c * x2 * (1.0 + x2 * (1.0 + x2 * (1.0 + x2)));
  first = c * x * (2.0 + x2 * (4.0 + x2 * (6.0 + 8.0 * x2))) * inv_half;
  second = c * (2.0 + x2 * (12.0 + x2 * (30.0 + 56.0 * x2))) * inv_half * inv_half;
}

}  // namespace
}  // namespace sotvsa::vsa
