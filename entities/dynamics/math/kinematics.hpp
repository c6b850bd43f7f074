// Forward kinematics: placements, velocities and accelerations of every body and frame.
//
// One idea: a single pass from the root to the leaves, each body's quantities computed
// from its parent's (Featherstone 2008, eq. 3.31 and Algorithm 4.x):
//   parentMi = placement_i * joint_i(q_i),      oMi = oMparent * parentMi
//   v_i = iXparent v_parent + S_i qd_i
//   a_i = iXparent a_parent + S_i qdd_i + v_i x (S_i qd_i)
// (v_i, a_i in the body frame, spatial: a_i is the derivative of the twist, not the
// classical acceleration of a point; see frame_classical_acceleration).
#pragma once

#include <Eigen/Core>

#include "dynamics/math/data.hpp"
#include "dynamics/math/model.hpp"

namespace sotvsa::dynamics {

using ConstVec = Eigen::Ref<const Eigen::VectorXd>;

// Writes data.liMi, data.oMi.
void forward_kinematics(const Model& model, Data& data, const ConstVec& q);
// Also data.v.
void forward_kinematics(const Model& model, Data& data, const ConstVec& q,
                        const ConstVec& v);
// Also data.a.
void forward_kinematics(const Model& model, Data& data, const ConstVec& q,
                        const ConstVec& v, const ConstVec& a);

// data.oMf from data.oMi (call after forward_kinematics).
void update_frame_placements(const Model& model, Data& data);
// One frame's placement from data.oMi, also stored in data.oMf[frame].
const Transform& update_frame_placement(const Model& model, Data& data, int frame);

// Twist of a frame (needs forward_kinematics with v): in the frame (local), or its linear
// part the velocity of the frame origin and both parts in world axes (local_world_aligned).
Motion frame_velocity(const Model& model, const Data& data, int frame, ReferenceFrame ref);

// Classical acceleration of a frame (needs forward_kinematics with v and a): the second
// time derivative of the origin's position and the angular acceleration,
//   a_classical = (a_lin + w x v_lin, a_ang)  (at the frame origin),
// in frame axes (local) or world axes (local_world_aligned). With a = 0 this is the
// Jacobian drift  dJ/dt v.
Motion frame_classical_acceleration(const Model& model, const Data& data, int frame,
                                    ReferenceFrame ref);

}  // namespace sotvsa::dynamics
