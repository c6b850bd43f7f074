// Eigen-decomposition of a symmetric matrix that allocates nothing once sized.
//
// What it is for: the support pseudo-inverse (ContactDynamics) and the support-consistent
// metric (TorqueHierarchy) decompose a symmetric matrix of a fixed size every tick.
// Eigen's SelfAdjointEigenSolver allocates on every compute() that asks for eigenvectors:
// forming Q of its tridiagonalisation takes a heap workspace (Eigen 3.4). This class runs
// the same algorithm, Householder tridiagonalisation then implicit symmetric QL with
// Wilkinson shifts, through the same Eigen routines, on storage sized once: its results
// are Eigen's to rounding (tests/sot/test_sot_symmetric_eigen.cpp).
#pragma once

#include <Eigen/Core>

namespace sotvsa::sot {

class SymmetricEigen {
public:
  SymmetricEigen() = default;
  explicit SymmetricEigen(Eigen::Index n) { resize(n); }
  void resize(Eigen::Index n);  // allocates; compute() on an n x n matrix then does not
  Eigen::Index size() const { return eigenvalues_.size(); }

  // A's eigenvalues (ascending) and orthonormal eigenvectors (columns, same order). Only
  // A's lower triangle is read. Returns false when A has a non-finite entry or the QL
  // iteration did not converge (then the results are unspecified). A must be size() x
  // size(); noexcept and allocation-free. (A plain matrix or a block binds to the Ref
  // directly; an expression, e.g. B.transpose(), is evaluated into a temporary at the
  // call site first.)
  bool compute(const Eigen::Ref<const Eigen::MatrixXd>& A) noexcept;

  const Eigen::VectorXd& eigenvalues() const { return eigenvalues_; }
  const Eigen::MatrixXd& eigenvectors() const { return eigenvectors_; }

private:
  Eigen::VectorXd eigenvalues_, subdiagonal_, householder_coefficients_, workspace_;
  Eigen::MatrixXd eigenvectors_;
};

}  // namespace sotvsa::sot
