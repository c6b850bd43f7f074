#include "dynamics/math/cholesky.hpp"

namespace sotvsa::dynamics {

// The ancestor loops below read model.dof_ancestors (k's ancestors, ascending): for the
// m-th ancestor i = anc[m] of k, the ancestors-or-self of i are anc[0..m].

bool factorize_mass_matrix(const Model& model, Data& data) {
  const int nv = model.nv;
  const int* anc_all = model.dof_ancestors.data();
  const int* begin = model.dof_ancestors_begin.data();
  auto& H = data.L;
  // Only the sparse lower triangle is read and written; copy it.
  for (int k = 0; k < nv; ++k) {
    H(k, k) = data.M(k, k);
    for (int m = begin[k]; m < begin[k + 1]; ++m) H(k, anc_all[m]) = data.M(k, anc_all[m]);
  }
  for (int k = nv - 1; k >= 0; --k) {
    const double hkk = H(k, k);
    if (!(hkk > 0.0)) return false;
    const int* anc = anc_all + begin[k];
    const int d = begin[k + 1] - begin[k];
    // i from k's parent up to the root; H_kj for j above i is still unscaled here.
    double* Hk = H.row(k).data();
    for (int m = d - 1; m >= 0; --m) {
      const int i = anc[m];
      double* Hi = H.row(i).data();
      const double a = Hk[i] / hkk;
      Hi[i] -= a * Hk[i];
      for (int n = 0; n < m; ++n) Hi[anc[n]] -= a * Hk[anc[n]];
      Hk[i] = a;
    }
    data.D[k] = hkk;
  }
  return true;
}

void solve_mass_matrix(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> x) {
  const int nv = model.nv;
  const int* anc_all = model.dof_ancestors.data();
  const int* begin = model.dof_ancestors_begin.data();
  const auto& L = data.L;
  // L' y = x: from the leaves up, each dof's value is final once its descendants are done.
  for (int i = nv - 1; i >= 0; --i) {
    const double xi = x[i];
    for (int m = begin[i]; m < begin[i + 1]; ++m) x[anc_all[m]] -= L(i, anc_all[m]) * xi;
  }
  // D z = y.
  x.array() /= data.D.array();
  // L x = z: from the root down.
  for (int i = 0; i < nv; ++i) {
    double s = x[i];
    for (int m = begin[i]; m < begin[i + 1]; ++m) s -= L(i, anc_all[m]) * x[anc_all[m]];
    x[i] = s;
  }
}

void solve_mass_matrix_columns(const Model& model, const Data& data, Eigen::Ref<Eigen::MatrixXd> X) {
  for (Eigen::Index c = 0; c < X.cols(); ++c) solve_mass_matrix(model, data, X.col(c));
}

void multiply_mass_matrix(const Model& model, const Data& data,
                          const Eigen::Ref<const Eigen::VectorXd>& x,
                          Eigen::Ref<Eigen::VectorXd> y) {
  const int nv = model.nv;
  const int* anc_all = model.dof_ancestors.data();
  const int* begin = model.dof_ancestors_begin.data();
  const auto& L = data.L;
  // y = L x.
  for (int i = 0; i < nv; ++i) {
    double s = x[i];
    for (int m = begin[i]; m < begin[i + 1]; ++m) s += L(i, anc_all[m]) * x[anc_all[m]];
    y[i] = s;
  }
  y.array() *= data.D.array();
  // y <- L' y: (L' y)_j = y_j + sum over descendants i of L_ij y_i. Going from the root
  // down, y_i is still unmodified when dof i adds to its ancestors (only i's descendants,
  // which come later, modify it).
  for (int i = 0; i < nv; ++i)
    for (int m = begin[i]; m < begin[i + 1]; ++m) y[anc_all[m]] += L(i, anc_all[m]) * y[i];
}

}  // namespace sotvsa::dynamics
