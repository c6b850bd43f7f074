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

#include "dynamics/math/data.hpp"
#include "dynamics/math/model.hpp"
#include "dynamics/math/sincos.hpp"
#include "dynamics/math/spatial.hpp"

namespace sotvsa::dynamics::detail {

// sin and cos of every revolute joint angle, into data.sin_q / cos_q (per body). Done in
// a pass of its own, before the kinematic chain, because these evaluations are independent
// of one another: the angles are gathered per body (0 for the other joints, whose sin and
// cos nobody reads) and evaluated in one vectorized batch.
inline void joint_sincos(const Model& model, const double* q, Data& data) {
  const int nb = model.nbodies();
  double* angle = data.joint_angle.data();
  for (int i = 1; i < nb; ++i) {
    const Body& b = model.bodies[i];
    angle[i] = b.type == JointType::revolute ? q[b.idx_q] : 0.0;
  }
  sincos_fast_batch(angle + 1, data.sin_q.data() + 1, data.cos_q.data() + 1, nb - 1);
}

// X = parentMbody(q) for the prismatic joint, the free flyer and the root (after
// joint_sincos), reading b.nq values from q. Out of line: rare next to the revolute case,
// which joint_transform does inline.
[[gnu::noinline]] inline void joint_transform_other(const Body& b, const double* q,
                                                    Transform& X) {
  const Matrix3& R = b.placement.R;
  const double* qi = q + b.idx_q;
  if (b.type == JointType::prismatic) {
    X.R = R;
    X.p = b.placement.p + qi[0] * R.col(2);
  } else if (b.type == JointType::free_flyer) {
    // q = (x, y, z, qx, qy, qz, qw); the quaternion is normalised here so that a
    // slightly drifted q still gives a rotation.
    const Eigen::Quaterniond quat(qi[6], qi[3], qi[4], qi[5]);
    const Matrix3 Rq = quat.normalized().toRotationMatrix();
    X.R.noalias() = R * Rq;
    X.p = R * Vector3(qi[0], qi[1], qi[2]) + b.placement.p;
  } else {
    X = Transform::identity();
  }
}

// Writes X = parentMbody(q) for body i (after joint_sincos), reading b.nq values from q.
inline void joint_transform(const Model& model, const Data& data, int i, const double* q,
                            Transform& X) {
  const Body& b = model.bodies[i];
  if (b.type != JointType::revolute) [[unlikely]] {
    joint_transform_other(b, q, X);
    return;
  }
  const Matrix3& R = b.placement.R;
  const double c = data.cos_q[i], s = data.sin_q[i];
  X.R.col(0) = c * R.col(0) + s * R.col(1);
  X.R.col(1) = c * R.col(1) - s * R.col(0);
  X.R.col(2) = R.col(2);
  X.p = b.placement.p;
}

// liMi and oMi of body i (after joint_sincos; the parent's oMi must be up to date).
inline void update_placement(const Model& model, Data& data, int i, const double* q) {
  // Everything read through model and data is looked up before the first store (after
  // it, the compiler would load it again).
  const int p = model.bodies[i].parent;
  Transform& X = data.liMi[i];
  Transform& oM = data.oMi[i];
  const Transform& oMp = data.oMi[p];
  joint_transform(model, data, i, q, X);
  if (p == 0) {
    oM = X;
  } else {
    // Into locals first: for the compiler a store into oM could change oMp, which it
    // would then load again for every column of the product.
    const Matrix3 R = oMp.R * X.R;
    const Vector3 t = oMp.R * X.p + oMp.p;
    oM.R = R;
    oM.p = t;
  }
}

// liMi only (algorithms in body frames that never need oMi).
inline void update_local_placement(const Model& model, Data& data, int i, const double* q) {
  joint_transform(model, data, i, q, data.liMi[i]);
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

// Column k of a 6-row matrix from its linear and angular halves. (Not a comma
// initializer: with -march=native, g++ 12 warns -Warray-bounds inside Eigen's AVX code for
// those.)
template <class MatrixType>
inline void set_column(MatrixType& J, int k, const Vector3& lin, const Vector3& ang) {
  J.col(k).template head<3>() = lin;
  J.col(k).template tail<3>() = ang;
}

// World-frame motion subspace columns of body b: oS = oMi * S, written into the b.nv
// columns starting at J's column b.idx_v.
template <class MatrixType>
inline void world_motion_subspace(const Body& b, const Transform& oMi, MatrixType&& J) {
  const Matrix3& R = oMi.R;
  const Vector3& p = oMi.p;
  switch (b.type) {
    case JointType::revolute: {
      const Vector3 z = R.col(2);
      set_column(J, b.idx_v, p.cross(z), z);
      break;
    }
    case JointType::prismatic:
      set_column(J, b.idx_v, R.col(2), Vector3::Zero());
      break;
    case JointType::free_flyer:
      for (int k = 0; k < 3; ++k) {
        set_column(J, b.idx_v + k, R.col(k), Vector3::Zero());
        set_column(J, b.idx_v + 3 + k, p.cross(R.col(k)), R.col(k));
      }
      break;
    case JointType::root: break;
  }
}

// The first pass of CRBA and of the centroidal momentum matrix at q: every body's world
// placement (data.oMi), its motion subspace in the world (data.J) and its inertia in the
// world (data.oYcrb, before the composite sums). The placements form a chain; what follows
// from them is independent per body and runs in a loop of its own, where the CPU overlaps
// the bodies.
inline void world_subspaces_and_inertias(const Model& model, Data& data, const double* q) {
  const int nb = model.nbodies();
  joint_sincos(model, q, data);
  for (int i = 1; i < nb; ++i) update_placement(model, data, i, q);
  // Pointers in locals (a map is one): read through data they are loaded again after
  // every store.
  const Body* bodies = model.bodies.data();
  const Transform* oMi = data.oMi.data();
  Inertia* Y = data.oYcrb.data();
  Eigen::Map<Matrix6x> J(data.J.data(), 6, data.J.cols());
  for (int i = 1; i < nb; ++i) {
    world_motion_subspace(bodies[i], oMi[i], J);
    bodies[i].inertia.transform_proper_into(oMi[i], Y[i]);
  }
}

}  // namespace sotvsa::dynamics::detail
