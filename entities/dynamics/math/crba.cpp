#include "dynamics/math/crba.hpp"

#include "dynamics/math/joint.hpp"

namespace sotvsa::dynamics {

const Eigen::MatrixXd& crba(const Model& model, Data& data, const ConstVec& q) {
  const int nb = model.nbodies();
  for (int i = 1; i < nb; ++i) {
    const Body& b = model.bodies[i];
    data.liMi[i] = detail::joint_transform(b, q.data() + b.idx_q);
    data.oMi[i] = b.parent == 0 ? data.liMi[i] : data.oMi[b.parent] * data.liMi[i];
    detail::world_motion_subspace(b, data.oMi[i], data.J);
    data.oYcrb[i] = b.inertia.transformed(data.oMi[i]);
  }
  for (int i = nb - 1; i >= 1; --i) {
    const Body& b = model.bodies[i];
    const Inertia& Ic = data.oYcrb[i];
    const auto& support = model.support_dofs[i];
    for (int k = b.idx_v; k < b.idx_v + b.nv; ++k) {
      const Motion s{data.J.col(k).head<3>(), data.J.col(k).tail<3>()};
      const Force F = Ic * s;
      Vector6 F6;
      F6 << F.lin, F.ang;
      // Ancestors' dofs (and this body's own dofs up to k): M_jk = oS_j' F_k.
      for (const int j : support) {
        if (j > k) break;
        const double m = data.J.col(j).dot(F6);
        data.M(j, k) = m;
        data.M(k, j) = m;
      }
    }
    if (b.parent != 0) data.oYcrb[b.parent] += Ic;
  }
  return data.M;
}

}  // namespace sotvsa::dynamics
