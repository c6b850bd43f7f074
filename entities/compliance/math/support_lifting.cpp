#include "compliance/math/support_lifting.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace sotvsa::compliance {

const char* describe(SupportKind kind) {
  switch (kind) {
    case SupportKind::isostatic: return "isostatic support (S Z invertible): gamma is linear in Gamma";
    case SupportKind::hyperstatic: return "hyperstatic support (nz < na): gamma is nonlinear in Gamma";
    case SupportKind::under_constrained:
      return "under-constrained support: rank(S Z) < nz, the locked robot can still move, so its compliance is "
             "unbounded; add support rows (a flat foot is 6)";
    case SupportKind::not_finite: return "the support Jacobian has a non-finite entry";
  }
  return "?";
}

namespace {
// Singular values of J_S below this fraction of the largest are rank-deficient rows
// (a redundant 4-point foot). H = S Z has singular values in [0, 1] (Z is orthonormal),
// so its test is absolute.
constexpr double kSupportRankTolerance = 1e-10;
// sigma_min(H) is found as sqrt(1 - sigma_max(Z_b)^2), resolved to ~1e-8 (the
// subtraction loses what is below 1e-16 in sigma^2): an under-constrained support gives
// sigma = 0 exactly in theory, rounding-level in practice, far below this.
constexpr double kLiftRankTolerance = 1e-6;
}  // namespace

SupportLifting::SupportLifting(int nv, int na, int ns) : nv_(nv), na_(na), ns_(ns) {
  if (na < 1) throw std::invalid_argument("na (actuated joints) must be >= 1, got " + std::to_string(na));
  if (nv < na)
    throw std::invalid_argument("nv (" + std::to_string(nv) + ") must be >= na (" + std::to_string(na) + ")");
  if (ns < 0) throw std::invalid_argument("ns (support rows) must be >= 0, got " + std::to_string(ns));
  if (ns > 0) svd_JS_ = Eigen::JacobiSVD<Eigen::MatrixXd>(ns, nv, Eigen::ComputeFullV);
  // Typical sizes preallocated: isostatic nz = na; hyperstatic resizes once.
  Z_.setZero(nv, na);
  H_.setZero(na, na);
  H_inverse_.setZero(na, na);
  L_.setZero(nv, na);
  lu_H_ = Eigen::PartialPivLU<Eigen::MatrixXd>(na);
  Zb_.setZero(nv - na, na);
  if (nv > na) svd_Zb_ = Eigen::JacobiSVD<Eigen::MatrixXd>(nv - na, na);
}

SupportKind SupportLifting::compute(const Eigen::MatrixXd& JS) noexcept {
  if (!JS.allFinite()) return kind_ = SupportKind::not_finite;
  Eigen::Index nz = nv_;
  if (ns_ > 0) {
    svd_JS_.compute(JS, Eigen::ComputeFullV);
    const auto& s = svd_JS_.singularValues();
    Eigen::Index rank = 0;
    const double tol = kSupportRankTolerance * (s.size() ? s[0] : 0.0);
    while (rank < s.size() && s[rank] > tol) ++rank;
    nz = nv_ - rank;
    if (Z_.cols() != nz) Z_.resize(nv_, nz);  // only when the contact set's rank changes
    Z_ = svd_JS_.matrixV().rightCols(nz);
  } else {
    if (Z_.cols() != nz) Z_.resize(nv_, nz);
    Z_.setIdentity();
  }
  if (nz > na_) {
    sigma_min_H_ = 0;
    return kind_ = SupportKind::under_constrained;
  }
  if (H_.cols() != nz) H_.resize(na_, nz);
  H_ = Z_.bottomRows(na_);
  if (nz == 0) {
    sigma_min_H_ = 0;
  } else if (nv_ == na_) {
    sigma_min_H_ = 1;  // H = Z, orthonormal
  } else {
    if (Zb_.cols() != nz) Zb_.resize(nv_ - na_, nz);
    Zb_ = Z_.topRows(nv_ - na_);
    svd_Zb_.compute(Zb_);
    const double s = svd_Zb_.singularValues()[0];
    sigma_min_H_ = std::sqrt(std::max(0.0, 1 - s * s));
  }
  if (nz == 0 || !(sigma_min_H_ > kLiftRankTolerance)) return kind_ = SupportKind::under_constrained;
  if (nz < na_) return kind_ = SupportKind::hyperstatic;
  lu_H_.compute(H_);
  // Solved against the identity rather than lu_H_.inverse(): that expression holds a copy
  // of the decomposition, three heap allocations per call.
  H_inverse_ = lu_H_.solve(Eigen::MatrixXd::Identity(na_, na_));
  L_.noalias() = Z_ * H_inverse_;
  return kind_ = SupportKind::isostatic;
}

void SupportLifting::set_hyperstatic_compliance(const Eigen::VectorXd& Gamma) noexcept {
  const Eigen::Index nz = Z_.cols();
  if (HtK_.rows() != nz) {  // once per contact set
    HtK_.resize(nz, na_);
    M_.resize(nz, nz);
    llt_M_ = Eigen::LLT<Eigen::MatrixXd>(nz);
  }
  HtK_ = H_.transpose() * Gamma.cwiseInverse().asDiagonal();
  M_.noalias() = HtK_ * H_;
  llt_M_.compute(M_);
  llt_M_.solveInPlace(HtK_);  // (H^T K H)^{-1} H^T K
  L_.noalias() = Z_ * HtK_;
}

Eigen::MatrixXd lift_on_base_block(const Eigen::MatrixXd& J, const Eigen::MatrixXd& JS, int na) {
  const Eigen::Index nb = JS.cols() - na;
  if (JS.rows() != nb || J.cols() != JS.cols() || nb < 1)
    throw std::invalid_argument("lift_on_base_block needs J_S square on the base (" + std::to_string(JS.rows()) + "x" +
                                std::to_string(JS.cols()) + " with na = " + std::to_string(na) + ") and J with " +
                                std::to_string(JS.cols()) + " columns (got " + std::to_string(J.cols()) + ")");
  Eigen::FullPivLU<Eigen::MatrixXd> lu(JS.leftCols(nb));
  if (!lu.isInvertible()) throw std::domain_error("the support's base block J_Sb is singular");
  return J.rightCols(na) - J.leftCols(nb) * lu.solve(JS.rightCols(na));
}

}  // namespace sotvsa::compliance
