// Inverse dynamics by the recursive Newton-Euler algorithm (Featherstone 2008, Table 5.1):
// the joint forces tau = M(q) qdd + b(q, v) that produce the accelerations qdd.
//
// One idea: gravity is a fictitious upward acceleration of the world (a_0 = -g), so it
// enters through the forward pass at no extra cost.
//   forward, root to leaves, body frames:
//     v_i = iXp v_p + S_i qd_i
//     a_i = iXp a_p + S_i qdd_i + v_i x (S_i qd_i)          (a_0 = -g)
//     f_i = I_i a_i + v_i x* (I_i v_i)                      (net force on body i)
//   backward, leaves to root:
//     tau_i = S_i' f_i,      f_p += pXi* f_i                (f_i becomes the joint force)
// The armature (rotor inertia, model.hpp) adds armature_k qdd_k to tau_k, so that tau =
// M qdd + b with crba's M. nonlinear_effects is the same with qdd = 0 (no armature term);
// generalized_gravity with v = qdd = 0, which skips the velocity products.
#pragma once

#include "dynamics/math/data.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/model.hpp"

namespace sotvsa::dynamics {

// tau = M(q) a + b(q, v) (M with the armature). Writes data.liMi, data.v, data.a_gf, data.f, data.tau; returns
// data.tau. (data.oMi is not updated.)
const Eigen::VectorXd& rnea(const Model& model, Data& data, const ConstVec& q,
                            const ConstVec& v, const ConstVec& a);

// b(q, v) = C(q, v) v + g(q), into data.nle.
const Eigen::VectorXd& nonlinear_effects(const Model& model, Data& data, const ConstVec& q,
                                         const ConstVec& v);

// g(q), the gradient of the potential energy, into data.g.
const Eigen::VectorXd& generalized_gravity(const Model& model, Data& data,
                                           const ConstVec& q);

}  // namespace sotvsa::dynamics
