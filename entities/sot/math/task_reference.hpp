// Desired task accelerations from references: the PD law that turns a tracking error into
// the e* of a task level,
//   e*_dd = a_ref + Kp (p_ref - p) + Kd (v_ref - v),
// and the errors of frame tasks on SO(3) and SE(3).
//
// The one idea for rotations: an orientation error is the rotation vector (log map) of
// the rotation that takes the current orientation to the reference, R_ref R^T, expressed
// in world axes, so that it pairs with the angular rows of the world-aligned frame
// Jacobians (ReferenceFrame::local_world_aligned: origin velocity and angular velocity
// in world axes). A 6-D frame error is then (p_ref - p, log(R_ref R^T)): for those
// Jacobians the translation and rotation errors decouple. (The screw log6 of T^-1 T_ref
// belongs with body-frame Jacobians instead.)
#pragma once

#include <Eigen/Core>

namespace sotvsa::sot {

// Rotation vector w with exp([w]x) = R, |w| in [0, pi]; accurate near 0 and near pi.
Eigen::Vector3d log_so3(const Eigen::Matrix3d& R);
// Rotation matrix exp([w]x) (Rodrigues), the inverse of log_so3.
Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w);

// log(R_ref R^T): the world-axes rotation vector from R to R_ref.
Eigen::Vector3d orientation_error(const Eigen::Matrix3d& R_ref, const Eigen::Matrix3d& R);

// 6-D error (linear; angular) of a frame placement (4x4 homogeneous) with respect to its
// reference, for world-aligned Jacobians: (p_ref - p, log(R_ref R^T)).
Eigen::Matrix<double, 6, 1> frame_error(const Eigen::Matrix4d& T_ref, const Eigen::Matrix4d& T);

// e* = a_ref + kp position_error + kd (v_ref - v), into out (all the same size; gains are
// scalars for every row). Allocates nothing.
void pd_acceleration(const Eigen::Ref<const Eigen::VectorXd>& a_ref,
                     const Eigen::Ref<const Eigen::VectorXd>& position_error,
                     const Eigen::Ref<const Eigen::VectorXd>& v_ref, const Eigen::Ref<const Eigen::VectorXd>& v,
                     double kp, double kd, Eigen::Ref<Eigen::VectorXd> out);

}  // namespace sotvsa::sot
