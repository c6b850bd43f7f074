#include "dynamics/math/crba.hpp"

#include "dynamics/math/joint.hpp"

namespace sotvsa::dynamics {

namespace {
using Pair = Eigen::Vector2d;
using AlignedPair = Eigen::Map<const Pair, Eigen::Aligned16>;

// R' v for the root's placement (R, p), R held by rows in locals (which the stores into M
// cannot alias: read through data, R would be loaded again for every column), the first
// two entries as one pair: R' v = sum over c of R.row(c)' v_c.
struct RootTransposed {
  Pair row01[3] = {Pair::Zero(), Pair::Zero(), Pair::Zero()};  // R(c, 0), R(c, 1)
  double row2[3] = {0.0, 0.0, 0.0};                             // R(c, 2)
  Vector3 p = Vector3::Zero();

  RootTransposed() = default;
  explicit RootTransposed(const Transform& X) : p(X.p) {
    for (int c = 0; c < 3; ++c) {
      row01[c] = Pair(X.R(c, 0), X.R(c, 1));
      row2[c] = X.R(c, 2);
    }
  }
  // (R' v)_{0,1} into xy, (R' v)_2 into z.
  void apply(const Vector3& v, Pair& xy, double& z) const {
    xy = row01[0] * v[0] + row01[1] * v[1] + row01[2] * v[2];
    z = row2[0] * v[0] + row2[1] * v[1] + row2[2] * v[2];
  }
};
}  // namespace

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
  const int* dof_body = model.dof_body.data();
  const double* armature = model.armature.data();
  const double* J = data.J.data();
  double* M = data.M.data();
  const Eigen::Index ld = data.M.outerStride();
  // With a free flyer, its 6 dofs support every dof of its subtree [6, ff_end) and their 6
  // entries of a column are the column's force expressed in the root frame,
  // M_{0:6,k} = (R'F_lin, R'(F_ang - p x F_lin)) for oM1 = (R, p): cheaper than six dot
  // products.
  int ff_end = 0;
  RootTransposed root;
  if (model.has_free_flyer) {
    const int after = model.subtree_end[1];
    ff_end = after < nb ? model.bodies[after].idx_v : model.nv;
    root = RootTransposed(data.oMi[1]);
  }
  for (int k = 0; k < model.nv; ++k) {
    const Inertia& Ic = data.oYcrb[dof_body[k]];
    // F_k = oIc_k oS_k, kept as two 3-vectors (a 6-vector assembled from two halves on the
    // stack stalls the loads that read it back).
    const double* s = J + 6 * k;
    const Vector3 sl(s[0], s[1], s[2]), sa(s[3], s[4], s[5]);
    const Vector3 Fl = Ic.m * sl - Ic.h.cross(sa);
    const Vector3 Fa = Ic.I * sa + Ic.h.cross(sl);
    double* Mk = M + ld * k;  // column k
    Mk[k] = sl.dot(Fl) + sa.dot(Fa) + armature[k];  // the rotor spins with dof k alone
    int first = begin[k];
    if (k >= 6 && k < ff_end) {
      Pair xy;
      double z;
      root.apply(Fl, xy, z);
      Mk[0] = M[k] = xy[0];
      Mk[1] = M[ld + k] = xy[1];
      Mk[2] = M[ld * 2 + k] = z;
      root.apply(Fa - root.p.cross(Fl), xy, z);
      Mk[3] = M[ld * 3 + k] = xy[0];
      Mk[4] = M[ld * 4 + k] = xy[1];
      Mk[5] = M[ld * 5 + k] = z;
      first += 6;
    }
    // Every other dof supporting k (its ancestors): M_jk = oS_j' F_k, as three products of
    // pairs (J's columns are 16-byte aligned: 6 doubles each from an aligned start), one
    // SSE2 multiply each where six scalar ones would be needed.
    const Pair f0(Fl[0], Fl[1]), f1(Fl[2], Fa[0]), f2(Fa[1], Fa[2]);
    for (int m = first; m < begin[k + 1]; ++m) {
      const int j = anc_all[m];
      const double* sj = J + 6 * j;
      const Pair t = AlignedPair(sj).cwiseProduct(f0) + AlignedPair(sj + 2).cwiseProduct(f1) +
                     AlignedPair(sj + 4).cwiseProduct(f2);
      const double mjk = t[0] + t[1];
      Mk[j] = mjk;
      M[ld * j + k] = mjk;
    }
  }
  return data.M;
}

}  // namespace sotvsa::dynamics
