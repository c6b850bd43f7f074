#include "dynamics/math/centroidal.hpp"

#include "dynamics/math/joint.hpp"

namespace sotvsa::dynamics {

const Matrix6x& centroidal_momentum_matrix(const Model& model, Data& data, const ConstVec& q,
                                           const ConstVec& v) {
  const int nb = model.nbodies();
  detail::world_subspaces_and_inertias(model, data, q.data());
  Vector3 h_total = Vector3::Zero();
  for (int i = nb - 1; i >= 1; --i) {
    const Body& b = model.bodies[i];
    if (b.parent != 0) data.oYcrb[b.parent] += data.oYcrb[i];
    else h_total += data.oYcrb[i].h;
  }
  data.com = h_total / model.total_mass;
  const Vector3& c = data.com;
  for (int i = 1; i < nb; ++i) {
    const Body& b = model.bodies[i];
    for (int k = b.idx_v; k < b.idx_v + b.nv; ++k) {
      const Motion s{data.J.col(k).head<3>(), data.J.col(k).tail<3>()};
      const Force F = data.oYcrb[i] * s;
      detail::set_column(data.Ag, k, F.lin, F.ang - c.cross(F.lin));
    }
  }
  const Vector6 hg = data.Ag * v;
  data.hg = Force::from(hg);
  return data.Ag;
}

const Force& centroidal_momentum_rate(const Model& model, Data& data, const ConstVec& q,
                                      const ConstVec& v, const ConstVec& a) {
  forward_kinematics(model, data, q, v, a);
  Force h_o, dh_o;
  Vector3 first_moment = Vector3::Zero();
  for (int i = 1; i < model.nbodies(); ++i) {
    const Inertia& I = model.bodies[i].inertia;
    const Transform& X = data.oMi[i];
    const Force hi = I * data.v[i];
    h_o += X.act(hi);
    dh_o += X.act(I * data.a[i] + cross_force(data.v[i], hi));
    first_moment += X.R * I.h + I.m * X.p;
  }
  data.com = first_moment / model.total_mass;
  const Vector3& c = data.com;
  data.hg = Force{h_o.lin, h_o.ang - c.cross(h_o.lin)};
  data.dhg = Force{dh_o.lin, dh_o.ang - c.cross(dh_o.lin)};
  return data.dhg;
}

const Force& centroidal_momentum_drift(const Model& model, Data& data, const ConstVec& q,
                                       const ConstVec& v) {
  data.tmp.setZero();
  return centroidal_momentum_rate(model, data, q, v, data.tmp);
}

}  // namespace sotvsa::dynamics
