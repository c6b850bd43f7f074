// Jacobians of frames: the linear map from v to a frame's twist.
//
// One idea: the columns of every Jacobian are the joints' motion subspaces S_j (one unit
// twist per dof) seen in the world, oS_j = oMj S_j (spatial: at the world origin). A frame
// attached to body i moves with the dofs that support i, so its Jacobian is the oS_j of
// those dofs, moved to the frame; every other column is zero. compute_joint_jacobians
// builds all of oS once (data.J) so that any number of frame Jacobians are cheap copies.
//
// Reference frames (see ReferenceFrame): local gives the twist in the frame's axes at its
// origin (J_local v = frame_velocity(local)); local_world_aligned gives the velocity of the
// frame origin and the angular velocity in world axes (the usual task Jacobian).
#pragma once

#include <Eigen/Core>

#include "dynamics/math/data.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/model.hpp"

namespace sotvsa::dynamics {

using MatrixRef = Eigen::Ref<Eigen::MatrixXd>;

// Forward kinematics (placements) and data.J (6 x nv, world, spatial). Returns data.J.
const Matrix6x& compute_joint_jacobians(const Model& model, Data& data, const ConstVec& q);

// The Jacobian (6 x nv) of a frame from data.J and data.oMi (after
// compute_joint_jacobians). Also updates data.oMf[frame].
void frame_jacobian(const Model& model, Data& data, int frame, ReferenceFrame ref,
                    MatrixRef J);

// Forward kinematics and the Jacobian of one frame, filling only its supporting columns
// (faster than compute_joint_jacobians when one frame is wanted). Writes data.oMi,
// data.J's supporting columns for that frame, data.oMf[frame].
void compute_frame_jacobian(const Model& model, Data& data, const ConstVec& q, int frame,
                            ReferenceFrame ref, MatrixRef J);

// Jacobian drift of a frame, dJ/dt v: its classical acceleration when the joint
// accelerations are zero (6-vector: linear, angular; see frame_classical_acceleration).
// Runs forward kinematics with (q, v, 0): writes data.oMi, data.v, data.a.
Motion frame_jacobian_drift(const Model& model, Data& data, const ConstVec& q,
                            const ConstVec& v, int frame, ReferenceFrame ref);

}  // namespace sotvsa::dynamics
