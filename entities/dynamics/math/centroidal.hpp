// Centroidal momentum: the robot's total linear momentum and its angular momentum about
// the centre of mass, in world axes (Orin, Goswami, Lee, "Centroidal dynamics of a humanoid
// robot", Autonomous Robots 2013), h_G = Ag(q) v, and its rate dh_G/dt = Ag qdd + dAg v.
//
// One idea: the momentum of a subtree moving rigidly with the dof's unit twist is its
// composite inertia times that twist, so Ag's column k is oIc_k oS_k (world, moment about
// the world origin) with the moment then moved to the CoM: n_G = n_O - c x f.
// For the rate, the moment about the moving CoM satisfies d/dt(n_G) = d/dt(n_O) - c x
// d/dt(f) (the term dc/dt x f vanishes since f = m dc/dt), and d/dt of the world-origin
// momentum is the sum of the bodies' net forces I_i a_i + v_i x* I_i v_i (no gravity).
#pragma once

#include "dynamics/math/data.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/model.hpp"

namespace sotvsa::dynamics {

// Ag into data.Ag (6 x nv: linear rows, then angular rows; returned), data.hg = Ag v,
// data.com. Writes what crba's first pass writes (liMi, oMi, J, oYcrb).
const Matrix6x& centroidal_momentum_matrix(const Model& model, Data& data, const ConstVec& q,
                                           const ConstVec& v);

// data.hg and data.dhg = Ag a + dAg v (returned; with a = 0 it is the drift dAg v), and
// data.com. Writes data.liMi, oMi, v, a.
const Force& centroidal_momentum_rate(const Model& model, Data& data, const ConstVec& q,
                                      const ConstVec& v, const ConstVec& a);

// dAg v (the rate with zero joint accelerations) into data.dhg.
const Force& centroidal_momentum_drift(const Model& model, Data& data, const ConstVec& q,
                                       const ConstVec& v);

}  // namespace sotvsa::dynamics
