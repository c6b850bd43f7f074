// Forward dynamics: the accelerations qdd = M(q)^-1 (tau - b(q, v)), M with the armature.
//
// Two ways, same result:
//  - aba: the articulated-body algorithm (Featherstone 2008, Table 7.1), O(n). One idea:
//    going up from the leaves, each subtree is replaced by the inertia it presents at its
//    joint once its own joint force is known (the articulated inertia IA and bias pA);
//    going down, each joint acceleration then follows from its parent's alone.
//      pass 1 (down): v_i, c_i = v_i x (S_i qd_i), IA_i = I_i, pA_i = v_i x* I_i v_i
//      pass 2 (up):   U = IA S, D = S'U, u = tau_i - S'pA,
//                     IA_p += pXi* (IA - U D^-1 U') iXp,  pA_p += pXi* (pA + IA' c + U D^-1 u)
//      pass 3 (down): a' = iXp a_p + c_i (a_0 = -g),  qdd_i = D^-1 (u - U'a'),  a_i = a' + S qdd_i
//    The free-flyer root (S = identity) solves its 6x6 system IA a = tau - pA directly.
//    The armature (rotor inertia, model.hpp) adds to D: D = S'U + armature, the rotor being
//    accelerated by its own dof alone; with it, a model whose fingers move no inertia
//    (D = 0 without it) has finite accelerations.
//  - forward_dynamics_cholesky: crba + nonlinear_effects + the sparse LTDL solve
//    (cholesky.hpp); it leaves M and its factor in data for reuse (operational-space
//    quantities need M^-1 J' anyway).
#pragma once

#include "dynamics/math/data.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/model.hpp"

namespace sotvsa::dynamics {

// Writes data.ddq (returned) and ABA's workspace (liMi, v, c_bias, Yaba, pa, U, Dinv, u,
// a_gf).
const Eigen::VectorXd& aba(const Model& model, Data& data, const ConstVec& q,
                           const ConstVec& v, const ConstVec& tau);

// Same result through M and its factorisation. Writes data.M, L, D, nle, ddq (and what
// crba and nonlinear_effects write). Returns data.ddq; if M is not positive definite (a
// model with a massless leaf), data.ddq is set to zero rather than to NaN.
const Eigen::VectorXd& forward_dynamics_cholesky(const Model& model, Data& data,
                                                 const ConstVec& q, const ConstVec& v,
                                                 const ConstVec& tau);

}  // namespace sotvsa::dynamics
