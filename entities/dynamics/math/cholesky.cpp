#include "dynamics/math/cholesky.hpp"

namespace sotvsa::dynamics {

bool factorize_mass_matrix(const Model& model, Data& data) {
  const int nv = model.nv;
  const auto& parent = model.parent_dof;
  Eigen::MatrixXd& H = data.L;
  // Only the sparse lower triangle is read and written; copy it.
  for (int k = 0; k < nv; ++k) {
    H(k, k) = data.M(k, k);
    for (int i = parent[k]; i >= 0; i = parent[i]) H(k, i) = data.M(k, i);
  }
  for (int k = nv - 1; k >= 0; --k) {
    const double hkk = H(k, k);
    if (!(hkk > 0.0)) return false;
    for (int i = parent[k]; i >= 0; i = parent[i]) {
      const double a = H(k, i) / hkk;
      for (int j = i; j >= 0; j = parent[j]) H(i, j) -= a * H(k, j);
      H(k, i) = a;
    }
    data.D[k] = hkk;
  }
  return true;
}

void solve_mass_matrix(const Model& model, const Data& data, Eigen::Ref<Eigen::VectorXd> x) {
  const int nv = model.nv;
  const auto& parent = model.parent_dof;
  const Eigen::MatrixXd& L = data.L;
  // L' y = x: from the leaves up, each dof's value is final once its descendants are done.
  for (int i = nv - 1; i >= 0; --i)
    for (int j = parent[i]; j >= 0; j = parent[j]) x[j] -= L(i, j) * x[i];
  // D z = y.
  x.array() /= data.D.array();
  // L x = z: from the root down.
  for (int i = 0; i < nv; ++i)
    for (int j = parent[i]; j >= 0; j = parent[j]) x[i] -= L(i, j) * x[j];
}

void solve_mass_matrix_columns(const Model& model, const Data& data, Eigen::Ref<Eigen::MatrixXd> X) {
  for (Eigen::Index c = 0; c < X.cols(); ++c) solve_mass_matrix(model, data, X.col(c));
}

void multiply_mass_matrix(const Model& model, const Data& data,
                          const Eigen::Ref<const Eigen::VectorXd>& x,
                          Eigen::Ref<Eigen::VectorXd> y) {
  const int nv = model.nv;
  const auto& parent = model.parent_dof;
  const Eigen::MatrixXd& L = data.L;
  // y = L x.
  for (int i = 0; i < nv; ++i) {
    double s = x[i];
    for (int j = parent[i]; j >= 0; j = parent[j]) s += L(i, j) * x[j];
    y[i] = s;
  }
  y.array() *= data.D.array();
  // y <- L' y: (L' y)_j = y_j + sum over descendants i of L_ij y_i. Going from the root
  // down, y_i is still unmodified when dof i adds to its ancestors (only i's descendants,
  // which come later, modify it).
  for (int i = 0; i < nv; ++i)
    for (int j = parent[i]; j >= 0; j = parent[j]) y[j] += L(i, j) * y[i];
}

}  // namespace sotvsa::dynamics
