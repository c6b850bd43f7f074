#include "compliance/math/box_qp.hpp"

#include <algorithm>
#include <cmath>

namespace sotvsa::compliance {

const char* describe(QpStatus status) {
  switch (status) {
    case QpStatus::optimal: return "optimal";
    case QpStatus::iteration_limit: return "active set: iteration limit reached (the feasible iterate is kept)";
    case QpStatus::not_positive_definite: return "active set: the Hessian is not positive definite";
  }
  return "?";
}

BoxQp::BoxQp(int n)
    : n_(n), active_(static_cast<std::size_t>(n), 0), Ht_(n, n), Et_(n, n), W_(n, n), S_(n, n), c_(n), p_(n), t_(n),
      nu_(n), z_(n), llt_H_(n), llt_S_(n) {}

QpStatus BoxQp::solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::VectorXd& lo,
                      const Eigen::VectorXd& hi, const Eigen::Ref<const Eigen::MatrixXd>& E, Eigen::VectorXd& x,
                      bool keep_working_set) noexcept {
  const Eigen::Index ne = E.cols();
  if (keep_working_set) {  // only the bounds x is still exactly on
    for (int i = 0; i < n_; ++i) {
      int& a = active_[static_cast<std::size_t>(i)];
      if ((a < 0 && x[i] != lo[i]) || (a > 0 && x[i] != hi[i])) a = 0;
    }
  } else {
    std::fill(active_.begin(), active_.end(), 0);
  }
  // Scales for the tolerances: a step is zero below 1e-13 of the box (small, so that the
  // cascade's proximal passes can refine a level to rounding; the rounding noise of a
  // step after a full one is handled by at_working_set_minimum below); a multiplier is
  // "of the wrong sign" only beyond rounding of the gradient.
  double box = 1e-300;  // the widest finite bound interval (or |x| + 1 where unbounded)
  for (int i = 0; i < n_; ++i) {
    const double w = hi[i] - lo[i];
    box = std::max(box, std::isfinite(w) ? w : std::abs(x[i]) + 1);
  }
  const double step_tol = 1e-13 * box;
  const int max_iterations = 10 * n_ + 20;
  // After a full, unblocked step x is the minimiser on the current working set: the next
  // computed step is rounding noise (cond(H~) can reach 1/regularization), so it is taken
  // as zero and only the multipliers are checked.
  bool at_working_set_minimum = false;
  for (iterations_ = 0; iterations_ < max_iterations; ++iterations_) {
    c_.noalias() = H * x;
    c_ -= g;  // gradient at x
    const double grad_scale = 1e-11 * (c_.cwiseAbs().maxCoeff() + g.cwiseAbs().maxCoeff() + 1e-300);
    // H~: H with the fixed variables' rows/columns replaced by identity; c~ = c there 0.
    Ht_ = H;
    for (int i = 0; i < n_; ++i)
      if (active_[static_cast<std::size_t>(i)] != 0) {
        Ht_.row(i).setZero();
        Ht_.col(i).setZero();
        Ht_(i, i) = 1;
        c_[i] = 0;
      }
    llt_H_.compute(Ht_);
    if (llt_H_.info() != Eigen::Success) return QpStatus::not_positive_definite;
    // Step p = -H~^{-1}(c~ + E~ nu) with E~^T p = 0 (E~: E with the fixed rows zero).
    t_ = c_;
    llt_H_.solveInPlace(t_);
    if (ne > 0) {
      auto Et = Et_.leftCols(ne);
      Et = E;
      for (int i = 0; i < n_; ++i)
        if (active_[static_cast<std::size_t>(i)] != 0) Et.row(i).setZero();
      auto W = W_.leftCols(ne);
      W = Et;
      llt_H_.solveInPlace(W);
      // The Schur complement, padded with identity to a fixed n x n (no reallocation).
      S_.setIdentity();
      S_.topLeftCorner(ne, ne).noalias() = Et.transpose() * W;
      nu_.setZero();
      nu_.head(ne).noalias() = Et.transpose() * t_;  // then negated: a negated product would
      nu_.head(ne) *= -1.0;                          // be evaluated into a heap temporary
      llt_S_.compute(S_);
      if (llt_S_.info() != Eigen::Success) return QpStatus::not_positive_definite;
      llt_S_.solveInPlace(nu_);
      p_ = -t_;
      p_.noalias() -= W * nu_.head(ne);
      // The Schur complement carries cond(H~) into E~^T p; project p back onto
      // ker E~^T (orthogonally, in the free coordinates) so that the equalities do not
      // drift and no dependent bound looks "moved" by rounding.
      S_.setIdentity();
      S_.topLeftCorner(ne, ne).noalias() = Et.transpose() * Et;
      llt_S_.compute(S_);
      if (llt_S_.info() != Eigen::Success) return QpStatus::not_positive_definite;
      nu_.setZero();
      nu_.head(ne).noalias() = Et.transpose() * p_;
      llt_S_.solveInPlace(nu_);
      p_.noalias() -= Et * nu_.head(ne);
      // the multipliers of E, again (used when p = 0): S nu = -E~^T H~^{-1} c~
      S_.setIdentity();
      S_.topLeftCorner(ne, ne).noalias() = Et.transpose() * W;
      llt_S_.compute(S_);
      nu_.setZero();
      nu_.head(ne).noalias() = Et.transpose() * t_;  // then negated: a negated product would
      nu_.head(ne) *= -1.0;                          // be evaluated into a heap temporary
      llt_S_.solveInPlace(nu_);
    } else {
      p_ = -t_;
    }
    for (int i = 0; i < n_; ++i)
      if (active_[static_cast<std::size_t>(i)] != 0) p_[i] = 0;

    if (at_working_set_minimum || p_.cwiseAbs().maxCoeff() <= step_tol) {
      // At the subproblem's optimum: bound multipliers z = H x - g + E nu on W.
      z_.noalias() = H * x;
      z_ -= g;
      if (ne > 0) z_.noalias() += E * nu_.head(ne);
      int worst = -1;
      double worst_value = -grad_scale;
      for (int i = 0; i < n_; ++i) {
        const int a = active_[static_cast<std::size_t>(i)];
        if (a == 0) continue;
        const double mu = a < 0 ? z_[i] : -z_[i];  // >= 0 when the bound holds x back
        if (mu < worst_value) {
          worst_value = mu;
          worst = i;
        }
      }
      if (worst < 0) return QpStatus::optimal;
      active_[static_cast<std::size_t>(worst)] = 0;
      at_working_set_minimum = false;
      continue;
    }
    // Ratio test: the first bound the step meets.
    double alpha = 1;
    int blocking = -1, side = 0;
    for (int i = 0; i < n_; ++i) {
      if (active_[static_cast<std::size_t>(i)] != 0) continue;
      if (p_[i] < -step_tol * 1e-2) {
        const double a = std::max(0.0, (lo[i] - x[i]) / p_[i]);
        if (a < alpha) alpha = a, blocking = i, side = -1;
      } else if (p_[i] > step_tol * 1e-2) {
        const double a = std::max(0.0, (hi[i] - x[i]) / p_[i]);
        if (a < alpha) alpha = a, blocking = i, side = 1;
      }
    }
    x.noalias() += alpha * p_;
    if (blocking >= 0) {
      active_[static_cast<std::size_t>(blocking)] = side;
      x[blocking] = side < 0 ? lo[blocking] : hi[blocking];
    } else {
      at_working_set_minimum = true;
    }
  }
  return QpStatus::iteration_limit;
}

}  // namespace sotvsa::compliance
