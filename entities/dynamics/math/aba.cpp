#include "dynamics/math/aba.hpp"

#include <Eigen/Cholesky>

#include "dynamics/math/cholesky.hpp"
#include "dynamics/math/crba.hpp"
#include "dynamics/math/joint.hpp"
#include "dynamics/math/rnea.hpp"

namespace sotvsa::dynamics {

using detail::joint_motion;

const Eigen::VectorXd& aba(const Model& model, Data& data, const ConstVec& q,
                           const ConstVec& v, const ConstVec& tau) {
  const int nb = model.nbodies();
  // Pass 1: velocities, bias accelerations, rigid inertias.
  detail::joint_sincos(model, q.data(), data);
  for (int i = 1; i < nb; ++i) {
    const Body& b = model.bodies[i];
    detail::update_local_placement(model, data, i, q.data());
    const Transform& X = data.liMi[i];
    const Motion vj = joint_motion(b, v.data() + b.idx_v);
    if (b.parent == 0) {
      data.v[i] = vj;
      data.c_bias[i] = Motion::zero();
    } else {
      data.v[i] = X.act_inv(data.v[b.parent]) + vj;
      data.c_bias[i] = data.v[i].cross(vj);
    }
    data.Yaba[i] = b.inertia.matrix();
    data.pa[i] = cross_force(data.v[i], b.inertia * data.v[i]);
  }
  // Pass 2: articulated inertias, leaves to root.
  for (int i = nb - 1; i >= 1; --i) {
    const Body& b = model.bodies[i];
    if (b.nv != 1) continue;  // the free flyer is the root: nothing above it
    Matrix6& Ia = data.Yaba[i];
    const int ax = detail::joint_axis_index(b);
    data.U[i] = Ia.col(ax);
    // D = S' IA S plus the rotor's inertia, which only this dof's acceleration moves.
    const double Dinv = 1.0 / (data.U[i][ax] + model.armature[b.idx_v]);
    data.Dinv[i] = Dinv;
    const Force& p = data.pa[i];
    data.u[i] = tau[b.idx_v] - (ax == 5 ? p.ang.z() : p.lin.z());
    if (b.parent == 0) continue;
    const Vector6& U = data.U[i];
    Ia.noalias() -= (Dinv * U) * U.transpose();
    const Vector6 pa6 = p.vector() + Ia * data.c_bias[i].vector() + (Dinv * data.u[i]) * U;
    data.Yaba[b.parent] += inertia6_to_parent(data.liMi[i], Ia);
    data.pa[b.parent] += data.liMi[i].act(Force::from(pa6));
  }
  // Pass 3: accelerations, root to leaves.
  const Motion minus_g{-model.gravity, Vector3::Zero()};
  for (int i = 1; i < nb; ++i) {
    const Body& b = model.bodies[i];
    const Transform& X = data.liMi[i];
    const Motion ap = X.act_inv(b.parent == 0 ? minus_g : data.a_gf[b.parent]) + data.c_bias[i];
    if (b.nv == 1) {
      const double qdd = data.Dinv[i] * (data.u[i] - data.U[i].dot(ap.vector()));
      data.ddq[b.idx_v] = qdd;
      Motion a = ap;
      if (b.type == JointType::revolute) a.ang.z() += qdd;
      else a.lin.z() += qdd;
      data.a_gf[i] = a;
    } else {
      // Free flyer: IA (a' + qdd) + pA + diag(armature) qdd = tau.
      const Vector6 rhs = tau.segment<6>(b.idx_v) - data.pa[i].vector();
      const auto rotor = model.armature.segment<6>(b.idx_v);
      if ((rotor.array() == 0.0).all()) [[likely]] {
        const Vector6 abs_acc = data.Yaba[i].llt().solve(rhs);
        data.ddq.segment<6>(b.idx_v) = abs_acc - ap.vector();
        data.a_gf[i] = Motion::from(abs_acc);
      } else {
        Matrix6 A = data.Yaba[i];
        A.diagonal() += rotor;
        const Vector6 qdd = A.llt().solve(rhs - data.Yaba[i] * ap.vector());
        data.ddq.segment<6>(b.idx_v) = qdd;
        data.a_gf[i] = Motion::from(ap.vector() + qdd);
      }
    }
  }
  return data.ddq;
}

const Eigen::VectorXd& forward_dynamics_cholesky(const Model& model, Data& data,
                                                 const ConstVec& q, const ConstVec& v,
                                                 const ConstVec& tau) {
  crba(model, data, q);
  nonlinear_effects(model, data, q, v);
  if (!factorize_mass_matrix(model, data)) {
    data.ddq.setZero();
    return data.ddq;
  }
  data.ddq = tau - data.nle;
  solve_mass_matrix(model, data, data.ddq);
  return data.ddq;
}

}  // namespace sotvsa::dynamics
