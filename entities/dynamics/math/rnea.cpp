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

// What the forward pass computes the body forces of: the full RNEA (v, qdd), the
// nonlinear effects (v, qdd = 0: a is not read) or gravity alone (v = qdd = 0: neither
// is read).
enum class Motions { velocity_and_acceleration, velocity, none };

// Forward pass: each body's placement, velocity and acceleration (gravity as the root's
// upward acceleration), and the force they take, data.f.
template <Motions motions>
void forward_pass(const Model& model, Data& data, const ConstVec& q, const double* v, const double* a) {
  const Motion minus_g{-model.gravity, Vector3::Zero()};
  detail::joint_sincos(model, q.data(), data);
  for (int i = 1; i < model.nbodies(); ++i) {
    const Body& b = model.bodies[i];
    detail::update_local_placement(model, data, i, q.data());
    const Transform& X = data.liMi[i];
    Motion& ai = data.a_gf[i];
    if constexpr (motions == Motions::none) {
      // Only the linear part of a_gf is nonzero when nothing moves: -g seen in the body.
      ai = X.act_inv(b.parent == 0 ? minus_g : data.a_gf[b.parent]);
      data.f[i] = b.inertia * ai;
    } else {
      Motion& vi = data.v[i];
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
        if constexpr (motions == Motions::velocity_and_acceleration) ai.ang.z() += a[b.idx_v];
      } else {
        const Motion vj = joint_motion(b, v + b.idx_v);
        if (b.parent == 0) {
          vi = vj;
          ai = X.act_inv(minus_g);
        } else {
          vi = X.act_inv(data.v[b.parent]) + vj;
          ai = X.act_inv(data.a_gf[b.parent]) + vi.cross(vj);
        }
        if constexpr (motions == Motions::velocity_and_acceleration) ai += joint_motion(b, a + b.idx_v);
      }
      const Inertia& I = b.inertia;
      data.f[i] = I * ai + cross_force(vi, I * vi);
    }
  }
}

}  // namespace

const Eigen::VectorXd& rnea(const Model& model, Data& data, const ConstVec& q,
                            const ConstVec& v, const ConstVec& a) {
  forward_pass<Motions::velocity_and_acceleration>(model, data, q, v.data(), a.data());
  backward_pass(model, data, data.tau);
  data.tau.array() += model.armature.array() * a.array();  // the rotors' own inertia
  return data.tau;
}

const Eigen::VectorXd& nonlinear_effects(const Model& model, Data& data, const ConstVec& q,
                                         const ConstVec& v) {
  forward_pass<Motions::velocity>(model, data, q, v.data(), nullptr);
  backward_pass(model, data, data.nle);
  return data.nle;
}

const Eigen::VectorXd& generalized_gravity(const Model& model, Data& data,
                                           const ConstVec& q) {
  forward_pass<Motions::none>(model, data, q, nullptr, nullptr);
  backward_pass(model, data, data.g);
  return data.g;
}

}  // namespace sotvsa::dynamics
