#include "sot/math/symmetric_eigen.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>

namespace sotvsa::sot {

void SymmetricEigen::resize(Eigen::Index n) {
  eigenvalues_.setZero(n);
  eigenvectors_.setZero(n, n);
  subdiagonal_.setZero(n > 0 ? n - 1 : 0);
  householder_coefficients_.setZero(n > 0 ? n - 1 : 0);
  workspace_.setZero(n);
}

bool SymmetricEigen::compute(const Eigen::Ref<const Eigen::MatrixXd>& A) noexcept {
  const Eigen::Index n = size();
  if (A.rows() != n || A.cols() != n) return false;
  if (n == 0) return true;
  // Scaled to [-1, 1] against over- and underflow, as SelfAdjointEigenSolver does; the
  // lower triangle's columns are scanned one by one (a triangular view's dense copy would
  // allocate), and a non-finite entry is refused here (maxCoeff may skip a NaN).
  double scale = 0;
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto column = A.col(j).tail(n - j);
    if (!column.allFinite()) return false;
    scale = std::max(scale, column.cwiseAbs().maxCoeff());
  }
  if (scale == 0) scale = 1;
  Eigen::MatrixXd& Q = eigenvectors_;
  if (n == 1) {
    eigenvalues_(0) = A(0, 0);
    Q(0, 0) = 1;
    return true;
  }
  Q.triangularView<Eigen::Lower>() = A / scale;
  // Q^T A Q = T (tridiagonal): the reflectors are left in Q's strict lower part...
  Eigen::internal::tridiagonalization_inplace(Q, householder_coefficients_);
  eigenvalues_ = Q.diagonal();
  subdiagonal_ = Q.diagonal<-1>();
  // ...and Q is formed in place from them, with our workspace (the step Eigen's own
  // solver allocates for).
  Eigen::HouseholderSequence<Eigen::MatrixXd, Eigen::VectorXd, Eigen::OnTheLeft>(Q, householder_coefficients_)
      .setLength(n - 1)
      .setShift(1)
      .evalTo(Q, workspace_);
  // QL iterations on T, accumulated into Q: Q becomes A's eigenvectors.
  constexpr Eigen::Index kMaxIterationsPerEigenvalue = 30;  // Eigen's default
  const Eigen::ComputationInfo info = Eigen::internal::computeFromTridiagonal_impl(
      eigenvalues_, subdiagonal_, kMaxIterationsPerEigenvalue, true, Q);
  eigenvalues_ *= scale;
  return info == Eigen::Success;
}

}  // namespace sotvsa::sot
