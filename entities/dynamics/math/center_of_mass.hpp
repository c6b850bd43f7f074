// Centre of mass of the moving bodies, its velocity, acceleration and Jacobian.
//
// One idea: the CoM is the mass-weighted mean of the body CoMs, c = (1/m) sum R_i h_i +
// m_i p_i (h_i = m_i c_i the first moment in the body frame), and a dof moves exactly the
// bodies of its subtree, so its Jacobian column is the velocity that the dof's unit twist
// oS_k = (v_k, w_k) (world, spatial) gives to the subtree's CoM, weighted by the subtree
// mass:   Jcom_k = (m_sub v_k + w_k x h_sub) / m,   h_sub = sum over the subtree of the
// world first moments (a backward pass).
// The drift dJcom/dt v is the CoM acceleration at zero joint acceleration:
//   m a_c = sum R_i (m_i a_lin + a_ang x h_i + w x (m_i v_lin + w x h_i))  (body frame terms)
#pragma once

#include "dynamics/math/data.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/model.hpp"

namespace sotvsa::dynamics {

// data.com (returned). Writes data.liMi, data.oMi.
const Vector3& center_of_mass(const Model& model, Data& data, const ConstVec& q);
// Also data.vcom and data.acom (the CoM acceleration with joint accelerations a; with
// a = 0 it is the drift dJcom/dt v). Writes data.v, data.a.
const Vector3& center_of_mass(const Model& model, Data& data, const ConstVec& q,
                              const ConstVec& v, const ConstVec& a);
// data.Jcom (3 x nv, returned) and data.com. Writes data.oMi, data.J, data.com_sub,
// data.mass_sub.
const Matrix3x& jacobian_center_of_mass(const Model& model, Data& data, const ConstVec& q);
// dJcom/dt v into data.acom (returned); also data.com, data.vcom.
const Vector3& center_of_mass_drift(const Model& model, Data& data, const ConstVec& q,
                                    const ConstVec& v);

}  // namespace sotvsa::dynamics
