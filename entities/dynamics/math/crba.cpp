#include "dynamics/math/crba.hpp"

#include "dynamics/math/joint.hpp"

namespace sotvsa::dynamics {

const Eigen::MatrixXd& crba(const Model& model, Data& data, const ConstVec& q) {
  const int nb = model.nbodies();
  detail::world_subspaces_and_inertias(model, data, q.data());
  // The composite inertias first, in a loop of their own: the adds form a chain up the
  // tree, and the columns below (independent per body) then overlap instead of waiting
  // on it.
  for (int i = nb - 1; i >= 1; --i) {
    const int p = model.bodies[i].parent;
    if (p != 0) data.oYcrb[p] += data.oYcrb[i];
  }
  const int* anc_all = model.dof_ancestors.data();
  const int* begin = model.dof_ancestors_begin.data();
  // With a free flyer, its 6 dofs support every other dof and their 6 entries of a column
  // are the column's force expressed in the root frame, M_{0:6,k} = (R'F_lin,
  // R'(F_ang - p x F_lin)) for oM1 = (R, p): cheaper than six dot products.
  const bool ff = model.has_free_flyer;
  const Transform& oM1 = data.oMi[ff ? 1 : 0];
  for (int i = nb - 1; i >= 1; --i) {
    const Body& b = model.bodies[i];
    const Inertia& Ic = data.oYcrb[i];
    for (int k = b.idx_v; k < b.idx_v + b.nv; ++k) {
      // F_k = oIc_k oS_k, kept as two 3-vectors (a 6-vector assembled from two halves
      // on the stack stalls the loads that read it back).
      const double* s = data.J.col(k).data();
      const Vector3 sl(s[0], s[1], s[2]), sa(s[3], s[4], s[5]);
      const Vector3 Fl = Ic.m * sl - Ic.h.cross(sa);
      const Vector3 Fa = Ic.I * sa + Ic.h.cross(sl);
      data.M(k, k) = sl.dot(Fl) + sa.dot(Fa) + model.armature[k];  // the rotor spins with dof k alone
      int first = begin[k];
      if (ff && i > 1 && begin[k + 1] - first >= 6 && anc_all[first] == 0) {
        const Vector3 fl = oM1.R.transpose() * Fl;
        const Vector3 fa = oM1.R.transpose() * (Fa - oM1.p.cross(Fl));
        for (int j = 0; j < 3; ++j) {
          data.M(j, k) = data.M(k, j) = fl[j];
          data.M(j + 3, k) = data.M(k, j + 3) = fa[j];
        }
        first += 6;
      }
      // Every other dof supporting k (its ancestors): M_jk = oS_j' F_k.
      for (int m = first; m < begin[k + 1]; ++m) {
        const int j = anc_all[m];
        const double* sj = data.J.col(j).data();
        // Summed as a tree: three short chains instead of one of six dependent adds.
        const double mjk = (sj[0] * Fl[0] + sj[1] * Fl[1]) + (sj[2] * Fl[2] + sj[3] * Fa[0]) +
                           (sj[4] * Fa[1] + sj[5] * Fa[2]);
        data.M(j, k) = mjk;
        data.M(k, j) = mjk;
      }
    }
  }
  return data.M;
}

}  // namespace sotvsa::dynamics
