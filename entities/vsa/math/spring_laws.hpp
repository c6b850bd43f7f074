// The spring laws of the built-in actuators, value and gradient, written once for double
// (AwasModel::evaluate, MaccepaModel::evaluate) and for the four lanes of the lockstep
// MPC kernel (vsa_lane_kernel.cpp), so both solve the same physics.
//
// Eigen-free on purpose: the kernel includes this header (see lanes.hpp). The trig
// arguments come in already evaluated (each caller has its own range handling).
#pragma once

namespace sotvsa::vsa {
// Internal linkage: the lockstep kernel instantiates these once per instruction set
// (lanes.hpp).
namespace {

// tau, K = d tau / d x1 and their gradients in (x1, x2): what a Gauss-Newton MPC needs.
template <class T>
struct SpringTerms {
  T torque, stiffness;
  T torque_dx1, torque_dx2;
  T stiffness_dx1, stiffness_dx2;
};

// AwAS: tau = k r^2 sin(2 phi), phi = x1, r = x2; s, c = sin(2 phi), cos(2 phi).
// In two parts: tau, K and grad tau (all a free-stiffness MPC needs), then grad K.
template <class T, class K>
[[gnu::always_inline]] inline void awas_torque_terms(K k, T r, T s, T c, SpringTerms<T>& m) {
  const T kr2 = k * r * r;
  m.torque = kr2 * s;
  m.stiffness = 2.0 * kr2 * c;
  m.torque_dx1 = m.stiffness;
  m.torque_dx2 = 2.0 * k * r * s;
}
template <class T, class K>
[[gnu::always_inline]] inline void awas_stiffness_gradient(K k, T r, T s, T c, SpringTerms<T>& m) {
  m.stiffness_dx1 = -4.0 * (k * r * r) * s;
  m.stiffness_dx2 = 4.0 * k * r * c;
}
template <class T, class K>
[[gnu::always_inline]] inline void awas_spring(K k, T r, T s, T c, SpringTerms<T>& m) {
  awas_torque_terms(k, r, s, c, m);
  awas_stiffness_gradient(k, r, s, c, m);
}

// MACCEPA: tau = k B C sin a (1 + beta / L), beta = x2 - (C - B),
// L^2 = B^2 + C^2 - 2 B C cos a; s, c = sin a, cos a and inv_l = 1 / L. The derivatives go
// through u = 1 / L and w = s u (tau = k B C (s + beta w)); the intermediate terms are
// returned for the scalar model's Hessians.
template <class T>
struct MaccepaTerms {
  T g, kg, beta;          // B C, k B C, x2 - (C - B)
  T u, u1, u2;            // 1/L and its first two derivatives in a
  T inv_l3, inv_l5;
  T w, w1, w2;            // s u and its first two derivatives in a
};

template <class T, class P>
[[gnu::always_inline]] inline T maccepa_length_squared(P b, P c_pin, T c) {
  return b * b + c_pin * c_pin - 2.0 * (b * c_pin) * c;
}

// In two parts, as for AwAS: tau, K, grad tau; then grad K (u2, w2: the longest terms).
template <class T, class P>
[[gnu::always_inline]] inline void maccepa_torque_terms(P k, P b, P c_pin, T x2, T s, T c, T inv_l,
                                                        MaccepaTerms<T>& q, SpringTerms<T>& m) {
  q.g = b * c_pin + T{};
  q.kg = k * q.g;
  q.beta = x2 - (c_pin - b);
  q.u = inv_l;
  q.inv_l3 = inv_l * inv_l * inv_l;
  q.u1 = -q.g * s * q.inv_l3;
  q.w = s * q.u;
  q.w1 = c * q.u + s * q.u1;
  m.torque = q.kg * (s + q.beta * q.w);
  m.stiffness = q.kg * (c + q.beta * q.w1);
  m.torque_dx1 = m.stiffness;
  m.torque_dx2 = q.kg * q.w;
}
template <class T>
[[gnu::always_inline]] inline void maccepa_stiffness_gradient(T s, T c, T inv_l, MaccepaTerms<T>& q,
                                                              SpringTerms<T>& m) {
  q.inv_l5 = q.inv_l3 * inv_l * inv_l;
  q.u2 = -q.g * c * q.inv_l3 + 3.0 * q.g * q.g * s * s * q.inv_l5;
  q.w2 = -s * q.u + 2.0 * c * q.u1 + s * q.u2;
  m.stiffness_dx1 = q.kg * (-s + q.beta * q.w2);
  m.stiffness_dx2 = q.kg * q.w1;
}
template <class T, class P>
[[gnu::always_inline]] inline void maccepa_spring(P k, P b, P c_pin, T x2, T s, T c, T inv_l, MaccepaTerms<T>& q,
                                                  SpringTerms<T>& m) {
  maccepa_torque_terms(k, b, c_pin, x2, s, c, inv_l, q, m);
  maccepa_stiffness_gradient(s, c, inv_l, q, m);
}

}  // namespace
}  // namespace sotvsa::vsa
