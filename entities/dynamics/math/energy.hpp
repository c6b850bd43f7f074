// Kinetic and potential energy of the moving bodies and the rotors.
//   T = 1/2 sum_i v_i' I_i v_i + 1/2 sum_k armature_k v_k^2  (= 1/2 v' M(q) v, crba's M),
//   U = - sum_i m_i g . c_i
// (U is zero when every CoM is at the world origin's height for g along -z.)
#pragma once

#include "dynamics/math/data.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/model.hpp"

namespace sotvsa::dynamics {

// Into data.kinetic_energy (returned). Writes data.liMi, oMi, v.
double kinetic_energy(const Model& model, Data& data, const ConstVec& q, const ConstVec& v);

// Into data.potential_energy (returned). Writes data.liMi, oMi.
double potential_energy(const Model& model, Data& data, const ConstVec& q);

}  // namespace sotvsa::dynamics
