#include "dynamics/math/crba.hpp"

#include "dynamics/math/joint.hpp"

namespace sotvsa::dynamics {

const Eigen::MatrixXd& crba(const Model& model, Data& data, const ConstVec& q) {
  const int nb = model.nbodies();
  detail::joint_sincos(model, q.data(), data);
  for (int i = 1; i < nb; ++i) {
    const Body& b = model.bodies[i];
    detail::update_placement(model, data, i, q.data());
    detail::world_motion_subspace(b, data.oMi[i], data.J);
    data.oYcrb[i] = b.inertia.transformed(data.oMi[i]);
  }
  const int* anc_all = model.dof_ancestors.data();
  const int* begin = model.dof_ancestors_begin.data();
  for (int i = nb - 1; i >= 1; --i) {
    const Body& b = model.bodies[i];
    const Inertia& Ic = data.oYcrb[i];
    for (int k = b.idx_v; k < b.idx_v + b.nv; ++k) {
      const auto s = data.J.col(k);
      const Vector3 sl = s.head<3>(), sa = s.tail<3>();
      Vector6 F;
      F.head<3>() = Ic.m * sl - Ic.h.cross(sa);
      F.tail<3>() = Ic.I * sa + Ic.h.cross(sl);
      data.M(k, k) = s.dot(F);
      // Every dof supporting k (its ancestors): M_jk = oS_j' F_k.
      for (int m = begin[k]; m < begin[k + 1]; ++m) {
        const int j = anc_all[m];
        const double mjk = data.J.col(j).dot(F);
        data.M(j, k) = mjk;
        data.M(k, j) = mjk;
      }
    }
    if (b.parent != 0) data.oYcrb[b.parent] += Ic;
  }
  return data.M;
}

}  // namespace sotvsa::dynamics
