// The three joint kinds, as the algorithms use them (internal to the library).
//
// One idea: every revolute / prismatic joint acts about the z axis of its body frame (the
// loader aligned the frames), so the joint transform is a rotation about z or a slide
// along z composed with the constant placement, and the motion subspace S is a unit
// vector: S = (0, 0, 0, 0, 0, 1) for revolute, (0, 0, 1, 0, 0, 0) for prismatic. The free
// flyer has S = identity (its velocity is the body twist in the body frame).
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "dynamics/math/model.hpp"
#include "dynamics/math/spatial.hpp"

namespace sotvsa::dynamics::detail {

// parentMbody(q) for body b, reading b.nq values from q.
inline Transform joint_transform(const Body& b, const double* q) {
  Transform X;
  switch (b.type) {
    case JointType::revolute: {
      const double c = std::cos(q[0]), s = std::sin(q[0]);
      const Matrix3& R = b.placement.R;
      X.R.col(0) = c * R.col(0) + s * R.col(1);
      X.R.col(1) = c * R.col(1) - s * R.col(0);
      X.R.col(2) = R.col(2);
      X.p = b.placement.p;
      break;
    }
    case JointType::prismatic:
      X.R = b.placement.R;
      X.p = b.placement.p + q[0] * b.placement.R.col(2);
      break;
    case JointType::free_flyer: {
      // q = (x, y, z, qx, qy, qz, qw); the quaternion is normalised here so that a
      // slightly drifted q still gives a rotation.
      const Eigen::Quaterniond quat(q[6], q[3], q[4], q[5]);
      const Transform J{quat.normalized().toRotationMatrix(), Vector3(q[0], q[1], q[2])};
      X = b.placement * J;
      break;
    }
    case JointType::root:
      break;
  }
  return X;
}

// S * qd for body b (a motion in the body frame).
inline Motion joint_motion(const Body& b, const double* qd) {
  Motion m;
  switch (b.type) {
    case JointType::revolute: m.ang.z() = qd[0]; break;
    case JointType::prismatic: m.lin.z() = qd[0]; break;
    case JointType::free_flyer:
      m.lin = Vector3(qd[0], qd[1], qd[2]);
      m.ang = Vector3(qd[3], qd[4], qd[5]);
      break;
    case JointType::root: break;
  }
  return m;
}

// S' f for a 1-dof body.
inline double joint_force(const Body& b, const Force& f) {
  return b.type == JointType::revolute ? f.ang.z() : f.lin.z();
}

// Index into a 6-vector (lin, ang) of the single dof of a 1-dof body.
inline int joint_axis_index(const Body& b) { return b.type == JointType::revolute ? 5 : 2; }

// World-frame motion subspace columns of body b: oS = oMi * S, written into the b.nv
// columns starting at J's column b.idx_v.
template <class MatrixType>
inline void world_motion_subspace(const Body& b, const Transform& oMi, MatrixType&& J) {
  const Matrix3& R = oMi.R;
  const Vector3& p = oMi.p;
  switch (b.type) {
    case JointType::revolute: {
      const Vector3 z = R.col(2);
      J.col(b.idx_v) << p.cross(z), z;
      break;
    }
    case JointType::prismatic:
      J.col(b.idx_v) << R.col(2), Vector3::Zero();
      break;
    case JointType::free_flyer:
      for (int k = 0; k < 3; ++k) {
        J.col(b.idx_v + k) << R.col(k), Vector3::Zero();
        J.col(b.idx_v + 3 + k) << p.cross(R.col(k)), R.col(k);
      }
      break;
    case JointType::root: break;
  }
}

}  // namespace sotvsa::dynamics::detail
