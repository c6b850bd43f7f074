#include "dynamics/math/rnea.hpp"

#include "dynamics/math/joint.hpp"

namespace sotvsa::dynamics {

using detail::joint_motion;

namespace {

// The backward pass shared by the three entry points: project and accumulate forces.
void backward_pass(const Model& model, Data& data, Eigen::VectorXd& out) {
  for (int i = model.nbodies() - 1; i >= 1; --i) {
    const Body& b = model.bodies[i];
    const Force& f = data.f[i];
    if (b.nv == 1) {
      out[b.idx_v] = detail::joint_force(b, f);
    } else {
      out.segment<3>(b.idx_v) = f.lin;
      out.segment<3>(b.idx_v + 3) = f.ang;
    }
    if (b.parent != 0) data.f[b.parent] += data.liMi[i].act(f);
  }
}

// Forward pass; with_acc false means qdd = 0 (a is not read).
template <bool with_acc>
void forward_pass(const Model& model, Data& data, const ConstVec& q, const ConstVec& v,
                  const double* a) {
  const Motion minus_g{-model.gravity, Vector3::Zero()};
  detail::joint_sincos(model, q.data(), data);
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies[i];
    detail::update_local_placement(model, data, i, q.data());
    const Transform& X = data.liMi[i];
    Motion& vi = data.v[i];
    Motion& ai = data.a_gf[i];
    if (b.type == JointType::revolute && b.parent != 0) [[likely]] {
      // S qd = (0, w e_z): the joint's terms written out, so that no temporary 6-vector
      // is stored in halves and loaded back whole (a stalled store forward per body).
      const double w = v[b.idx_v];
      vi = X.act_inv(data.v[b.parent]);
      vi.ang.z() += w;
      ai = X.act_inv(data.a_gf[b.parent]);
      ai.lin.x() += vi.lin.y() * w;
      ai.lin.y() -= vi.lin.x() * w;
      ai.ang.x() += vi.ang.y() * w;
      ai.ang.y() -= vi.ang.x() * w;
      if constexpr (with_acc) ai.ang.z() += a[b.idx_v];
    } else {
      const Motion vj = joint_motion(b, v.data() + b.idx_v);
      if (b.parent == 0) {
        vi = vj;
        ai = X.act_inv(minus_g);
      } else {
        vi = X.act_inv(data.v[b.parent]) + vj;
        ai = X.act_inv(data.a_gf[b.parent]) + vi.cross(vj);
      }
      if constexpr (with_acc) ai += joint_motion(b, a + b.idx_v);
    }
    const Inertia& I = b.inertia;
    data.f[i] = I * ai + cross_force(vi, I * vi);
  }
}

}  // namespace

const Eigen::VectorXd& rnea(const Model& model, Data& data, const ConstVec& q,
                            const ConstVec& v, const ConstVec& a) {
  forward_pass<true>(model, data, q, v, a.data());
  backward_pass(model, data, data.tau);
  data.tau.array() += model.armature.array() * a.array();  // the rotors' own inertia
  return data.tau;
}

const Eigen::VectorXd& nonlinear_effects(const Model& model, Data& data, const ConstVec& q,
                                         const ConstVec& v) {
  forward_pass<false>(model, data, q, v, nullptr);
  backward_pass(model, data, data.nle);
  return data.nle;
}

const Eigen::VectorXd& generalized_gravity(const Model& model, Data& data,
                                           const ConstVec& q) {
  const Motion minus_g{-model.gravity, Vector3::Zero()};
  detail::joint_sincos(model, q.data(), data);
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies[i];
    detail::update_local_placement(model, data, i, q.data());
    const Transform& X = data.liMi[i];
    // Only the linear part of a_gf is nonzero when nothing moves: -g seen in the body.
    Motion& ai = data.a_gf[i];
    ai = X.act_inv(b.parent == 0 ? minus_g : data.a_gf[b.parent]);
    data.f[i] = b.inertia * ai;
  }
  backward_pass(model, data, data.g);
  return data.g;
}

}  // namespace sotvsa::dynamics
