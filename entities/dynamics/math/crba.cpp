#include "dynamics/math/crba.hpp"

#include <cstddef>

#include "dynamics/math/joint.hpp"

namespace sotvsa::dynamics {

namespace {
using Pair = Eigen::Vector2d;
using AlignedPair = Eigen::Map<const Pair, Eigen::Aligned16>;

// s' F for a column s of J (16-byte aligned: J's columns are 6 doubles each from an
// aligned start) and F = (f0, f1, f2) by pairs: three SSE2 multiplies where six scalar
// ones would be needed.
inline double pair_dot(const double* s, const Pair& f0, const Pair& f1, const Pair& f2) {
  const Pair t = AlignedPair(s).cwiseProduct(f0) + AlignedPair(s + 2).cwiseProduct(f1) +
                 AlignedPair(s + 4).cwiseProduct(f2);
  return t[0] + t[1];
}

// The free flyer's block: its 6 dofs support every dof k of its subtree, [6, end), and
// their entries of column k are F_k expressed in the root frame,
//   M_{0:6,k} = (R'F_lin, R'(F_ang - p x F_lin))   for oM1 = (R, p),
// i.e. oM1.act_inv(F_k) (spatial.hpp), written out here because it is cheaper than six
// dot products and pairs across columns. Done after the columns, from the forces they left in
// F (6 x nv), two columns k, k + 1 at a time: each statement then works on a pair of
// entries (one SSE2 instruction where the column-by-column form needs two), whose halves
// go to M's rows 0..5 and which is stored whole into M's columns 0..5 (rows k, k + 1).
struct FreeFlyerBlock {
  Pair r[3][3];  // R(a, b) in both lanes
  Pair p[3];
  explicit FreeFlyerBlock(const Transform& oM1) {
    for (int a = 0; a < 3; ++a) {
      p[a] = Pair::Constant(oM1.p[a]);
      for (int b = 0; b < 3; ++b) r[a][b] = Pair::Constant(oM1.R(a, b));
    }
  }
  // The six entries for the dofs k, k + 1 (M_{j,k} and M_{j,k+1} of row j = lanes 0, 1),
  // from F's columns k and k + 1 (F_lin, F_ang, 16-byte aligned), regrouped by entry.
  void columns(const double* F, Eigen::Index k, Pair out[6]) const {
    using Map = Eigen::Map<const Pair, Eigen::Aligned16>;
    const double* a = F + 6 * k;
    const double* b = a + 6;
    const Pair a01 = Map(a), a23 = Map(a + 2), a45 = Map(a + 4);
    const Pair b01 = Map(b), b23 = Map(b + 2), b45 = Map(b + 4);
    const Pair l0(a01[0], b01[0]), l1(a01[1], b01[1]), l2(a23[0], b23[0]);
    const Pair n0(a23[1], b23[1]), n1(a45[0], b45[0]), n2(a45[1], b45[1]);
    const Pair g0 = n0 - (p[1].cwiseProduct(l2) - p[2].cwiseProduct(l1));
    const Pair g1 = n1 - (p[2].cwiseProduct(l0) - p[0].cwiseProduct(l2));
    const Pair g2 = n2 - (p[0].cwiseProduct(l1) - p[1].cwiseProduct(l0));
    for (int c = 0; c < 3; ++c) {
      out[c] = (r[0][c].cwiseProduct(l0) + r[1][c].cwiseProduct(l1)) + r[2][c].cwiseProduct(l2);
      out[c + 3] =
          (r[0][c].cwiseProduct(g0) + r[1][c].cwiseProduct(g1)) + r[2][c].cwiseProduct(g2);
    }
  }
};

void free_flyer_block(const Transform& oM1, const Matrix6x& F, int end, Eigen::MatrixXd& Mat) {
  const FreeFlyerBlock X(oM1);
  const Eigen::Index ld = Mat.outerStride();
  double* M = Mat.data();
  Pair out[6];
  Eigen::Index k = 6;
  for (; k + 1 < end; k += 2) {
    X.columns(F.data(), k, out);
    double* Mk = M + ld * k;
    for (int j = 0; j < 6; ++j) {
      Eigen::Map<Pair>(M + ld * j + k) = out[j];
      Mk[j] = out[j][0];
      Mk[ld + j] = out[j][1];
    }
  }
  if (k < end) {  // an odd count: the last column alone (its pair's first lane unused)
    X.columns(F.data(), k - 1, out);
    double* Mk = M + ld * k;
    for (int j = 0; j < 6; ++j) Mk[j] = M[ld * j + k] = out[j][1];
  }
}
}  // namespace

const Eigen::MatrixXd& crba(const Model& model, Data& data, const ConstVec& q) {
  const int nb = model.nbodies();
  detail::world_subspaces_and_inertias(model, data, q.data());
  // The composite inertias first, in a loop of their own: the adds form a chain up the
  // tree, and the columns below (independent per body) then overlap instead of waiting
  // on it.
  const Body* bodies = model.bodies.data();
  Inertia* Y = data.oYcrb.data();
  for (int i = nb - 1; i >= 1; --i) {
    const int p = bodies[i].parent;
    if (p != 0) Y[p] += Y[i];
  }
  const int* anc_all = model.dof_ancestors.data();
  const int* begin = model.dof_ancestors_begin.data();
  const int* dof_body = model.dof_body.data();
  const double* armature = model.armature.data();
  const double* J = data.J.data();
  double* M = data.M.data();
  const Eigen::Index ld = data.M.outerStride();
  double* F = data.Fcrb.data();
  // The free flyer's dofs 0..5 support the dofs [6, ff_end) of its subtree; their entries
  // come after the columns (free_flyer_block).
  int ff_end = 0;
  if (model.has_free_flyer) {
    const int after = model.subtree_end[1];
    ff_end = after < nb ? model.bodies[after].idx_v : model.nv;
  }
  const int nv = model.nv;
  for (int k = 0; k < nv; ++k) {
    const Inertia& Ic = Y[dof_body[k]];
    // F_k = oIc_k oS_k, kept as two 3-vectors (a 6-vector assembled from two halves on the
    // stack stalls the loads that read it back).
    const double* s = J + 6 * k;
    const Vector3 sl(s[0], s[1], s[2]), sa(s[3], s[4], s[5]);
    const Vector3 Fl = Ic.m * sl - Ic.h.cross(sa);
    const Vector3 Fa = Ic.I * sa + Ic.h.cross(sl);
    double* Mk = M + ld * k;  // column k
    const Pair f0(Fl[0], Fl[1]), f1(Fl[2], Fa[0]), f2(Fa[1], Fa[2]);
    Mk[k] = pair_dot(s, f0, f1, f2) + armature[k];  // the rotor spins with dof k alone
    int first = begin[k];
    if (k >= 6 && k < ff_end) {
      Eigen::Map<Pair, Eigen::Aligned16>(F + 6 * k) = f0;
      Eigen::Map<Pair, Eigen::Aligned16>(F + 6 * k + 2) = f1;
      Eigen::Map<Pair, Eigen::Aligned16>(F + 6 * k + 4) = f2;
      first += 6;
    }
    // Every other dof supporting k (its ancestors): M_jk = oS_j' F_k.
    for (int m = first; m < begin[k + 1]; ++m) {
      const std::ptrdiff_t j = anc_all[m];  // widened once: the address arithmetic is 64-bit
      const double mjk = pair_dot(J + 6 * j, f0, f1, f2);
      Mk[j] = mjk;
      M[ld * j + k] = mjk;
    }
  }
  if (ff_end > 6) free_flyer_block(data.oMi[1], data.Fcrb, ff_end, data.M);
  return data.M;
}

}  // namespace sotvsa::dynamics
