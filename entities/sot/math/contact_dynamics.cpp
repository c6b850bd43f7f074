#include "sot/math/contact_dynamics.hpp"

#include <stdexcept>
#include <string>

namespace sotvsa::sot {

ContactDynamics::ContactDynamics(int nv, int na, int contact_rows)
    : nv_(nv), na_(na), nc_(contact_rows), llt_(nv > 0 ? nv : 0) {
  if (nv < 1) throw std::invalid_argument("ContactDynamics: nv (velocities) must be >= 1, got " + std::to_string(nv));
  if (na < 1 || na > nv)
    throw std::invalid_argument("ContactDynamics: na (actuated joints) must be in [1, nv = " + std::to_string(nv) +
                                "], got " + std::to_string(na));
  if (contact_rows < 0)
    throw std::invalid_argument("ContactDynamics: contact_rows must be >= 0, got " + std::to_string(contact_rows));
  Y_.setZero(nv, nc_);
  AinvST_.setZero(nv, na);
  Ainv_b_.setZero(nv);
  M_.setZero(nc_, nc_);
  eig_.resize(nc_);
  Lambda_.setZero(nc_, nc_);
  c_.setZero(nc_);
  B_.setZero(nv, na);
  F_.setZero(nc_, na);
  Phi_.setZero(na, na);
  qdd0_.setZero(nv);
  f0_.setZero(nc_);
}

bool ContactDynamics::compute(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b,
                              const Eigen::Ref<const Eigen::MatrixXd>& J_S,
                              const Eigen::Ref<const Eigen::VectorXd>& a_S) {
  llt_.compute(A);
  if (llt_.info() != Eigen::Success) return false;
  // A^-1 S^T: the last na columns of A^-1 (S^T = [0; I]).
  AinvST_.setZero();
  AinvST_.bottomRows(na_).setIdentity();
  llt_.solveInPlace(AinvST_);
  Ainv_b_ = b;
  llt_.solveInPlace(Ainv_b_);
  B_ = AinvST_;
  qdd0_ = -Ainv_b_;
  rank_ = 0;
  if (nc_ > 0) {
    Y_ = J_S.transpose();
    llt_.solveInPlace(Y_);
    M_.noalias() = J_S * Y_;
    // Lambda_S = M^+ from the eigen-decomposition of the symmetric PSD M: the same path
    // for full-rank supports and for redundant ones (corner points), with a rank
    // threshold relative to the largest eigenvalue.
    if (!eig_.compute(M_)) return false;
    const auto& lambda = eig_.eigenvalues();  // ascending
    const auto& V = eig_.eigenvectors();
    const double lmax = lambda(nc_ - 1);
    Lambda_.setZero();
    for (int k = 0; k < nc_; ++k) {
      if (!(lambda(k) > 1e-10 * lmax)) continue;
      ++rank_;
      Lambda_.noalias() += (1.0 / lambda(k)) * V.col(k) * V.col(k).transpose();
    }
    c_.noalias() = J_S * Ainv_b_;
    c_ -= a_S;
    f0_.noalias() = Lambda_ * c_;
    // Y^T S^T = (S Y)^T = the last na rows of Y, transposed.
    F_.noalias() = -Lambda_ * Y_.bottomRows(na_).transpose();
    B_.noalias() += Y_ * F_;
    qdd0_.noalias() += Y_ * f0_;
  }
  // Phi = S B, symmetric in exact arithmetic: symmetrised so that its eigen-decomposition
  // (the support-consistent metric) sees a symmetric matrix.
  Phi_ = B_.bottomRows(na_);
  for (int i = 0; i < na_; ++i)
    for (int j = 0; j < i; ++j) Phi_(i, j) = Phi_(j, i) = 0.5 * (Phi_(i, j) + Phi_(j, i));
  return B_.allFinite() && qdd0_.allFinite() && f0_.allFinite() && F_.allFinite();
}

void ContactDynamics::acceleration(const Eigen::Ref<const Eigen::VectorXd>& tau, Eigen::Ref<Eigen::VectorXd> qdd) const {
  qdd = qdd0_;
  qdd.noalias() += B_ * tau;
}

void ContactDynamics::contact_force(const Eigen::Ref<const Eigen::VectorXd>& tau, Eigen::Ref<Eigen::VectorXd> f) const {
  f = f0_;
  f.noalias() += F_ * tau;
}

}  // namespace sotvsa::sot
