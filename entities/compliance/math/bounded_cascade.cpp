#include "compliance/math/bounded_cascade.hpp"

#include <stdexcept>
#include <string>

namespace sotvsa::compliance {

BoundedCascade::BoundedCascade(int na, double regularization, int proximal_iterations)
    : na_(na), regularization_(regularization), proximal_iterations_(proximal_iterations), qp_(na), H_(na, na),
      g0_(na), g_(na) {
  if (proximal_iterations < 0) throw std::invalid_argument("proximal_iterations must be >= 0");
  if (!(regularization > 0 && regularization < 1))
    throw std::invalid_argument("the cascade's regularization must be in (0, 1) (relative to ||Cv_k||^2), got " +
                                std::to_string(regularization));
}

QpStatus BoundedCascade::solve(const NullSpaceHierarchy& h, const std::vector<Eigen::MatrixXd>& Cv,
                               const std::vector<Eigen::VectorXd>& v, const Eigen::VectorXd& lo,
                               const Eigen::VectorXd& hi, const Eigen::VectorXd& Gamma_ref,
                               Eigen::VectorXd& Gamma) noexcept {
  Gamma = Gamma_ref.cwiseMax(lo).cwiseMin(hi);
  QpStatus status = QpStatus::optimal;
  iterations_ = 0;
  int fixed = 0;  // columns of the row space the levels above fixed
  const auto record = [&](QpStatus s) {
    iterations_ += qp_.iterations();
    if (status == QpStatus::optimal) status = s;
  };
  for (int k = 0; k < h.levels(); ++k) {
    if (fixed == na_) break;  // nothing left to choose
    const double scale = h.level_norm(k);
    const double eps = regularization_ * scale * scale + 1e-300;
    H_.noalias() = Cv[k].transpose() * Cv[k];
    H_.diagonal().array() += eps;
    g0_.noalias() = Cv[k].transpose() * v[k];
    for (int pass = 0; pass <= proximal_iterations_; ++pass) {
      g_ = g0_ + eps * Gamma;  // anchored at the last iterate
      // later passes: the same constraints, so the last working set is a good guess
      record(qp_.solve(H_, g_, lo, hi, h.row_space().leftCols(fixed), Gamma, pass > 0));
    }
    fixed = h.row_space_end(k);
  }
  if (fixed < na_) {  // the last level: nearest the reference among the optima
    H_.setIdentity();
    g_ = Gamma_ref;
    record(qp_.solve(H_, g_, lo, hi, h.row_space().leftCols(fixed), Gamma));
  }
  return status;
}

}  // namespace sotvsa::compliance
