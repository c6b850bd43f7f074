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
    : n_(n), active_(static_cast<std::size_t>(n), 0), free_(static_cast<std::size_t>(n), 0),
      separable_(static_cast<std::size_t>(n), 0), Hf_(n, n), Ef_(n, n), W_(n, n), S_(n, n), c_(n), p_(n), t_(n),
      nu_(n), z_(n), pf_(n) {}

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
  // Separable variables: solved here, exactly, and never part of the working set's
  // iterations (their bound, if any, is reported in active()).
  for (int i = 0; i < n_; ++i) {
    bool alone = H(i, i) > 0 && (ne == 0 || E.row(i).cwiseAbs().maxCoeff() == 0);
    for (int j = 0; alone && j < n_; ++j) alone = j == i || (H(i, j) == 0 && H(j, i) == 0);
    separable_[static_cast<std::size_t>(i)] = alone;
    if (!alone) continue;
    const double xi = g[i] / H(i, i);
    int& a = active_[static_cast<std::size_t>(i)];
    if (xi <= lo[i]) x[i] = lo[i], a = -1;
    else if (xi >= hi[i]) x[i] = hi[i], a = 1;
    else x[i] = xi, a = 0;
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
  // computed step is rounding noise (cond(H_FF) can reach 1/regularization), so it is
  // taken as zero and only the multipliers are checked.
  bool at_working_set_minimum = false;
  for (iterations_ = 0; iterations_ < max_iterations; ++iterations_) {
    c_.noalias() = H * x;
    c_ -= g;  // gradient at x
    const double grad_scale = 1e-11 * (c_.cwiseAbs().maxCoeff() + g.cwiseAbs().maxCoeff() + 1e-300);
    // The free set F: neither on a bound of the working set nor separable.
    Eigen::Index nf = 0;
    for (int i = 0; i < n_; ++i)
      if (active_[static_cast<std::size_t>(i)] == 0 && !separable_[static_cast<std::size_t>(i)])
        free_[static_cast<std::size_t>(nf++)] = i;
    p_.setZero();
    if (ne > 0) nu_.head(ne).setZero();
    if (nf > 0) {
      auto Hf = Hf_.topLeftCorner(nf, nf);
      auto t = t_.head(nf);
      for (Eigen::Index b = 0; b < nf; ++b) {
        const int jb = free_[static_cast<std::size_t>(b)];
        for (Eigen::Index a = 0; a < nf; ++a) Hf(a, b) = H(free_[static_cast<std::size_t>(a)], jb);
        t[b] = c_[jb];
      }
      // In place on Hf's storage (an LLT of a Ref holds no matrix of its own).
      Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt_H(Hf);
      if (llt_H.info() != Eigen::Success) return QpStatus::not_positive_definite;
      // Step p_F = -H_FF^{-1}(c_F + E_F nu) with E_F^T p_F = 0.
      llt_H.solveInPlace(t);
      auto pf = pf_.head(nf);
      if (ne > 0) {
        auto Ef = Ef_.topLeftCorner(nf, ne);
        for (Eigen::Index a = 0; a < nf; ++a) Ef.row(a) = E.row(free_[static_cast<std::size_t>(a)]);
        auto W = W_.topLeftCorner(nf, ne);
        W = Ef;
        llt_H.solveInPlace(W);
        auto S = S_.topLeftCorner(ne, ne);
        auto nu = nu_.head(ne);
        S.noalias() = Ef.transpose() * W;
        nu.noalias() = Ef.transpose() * t;  // then negated: a negated product would
        nu *= -1.0;                         // be evaluated into a heap temporary
        {
          Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt_S(S);
          if (llt_S.info() != Eigen::Success) return QpStatus::not_positive_definite;
          llt_S.solveInPlace(nu);
        }
        pf = -t;
        pf.noalias() -= W * nu;
        // The Schur complement carries cond(H_FF) into E_F^T p; project p back onto
        // ker E_F^T (orthogonally, in the free coordinates) so that the equalities do
        // not drift and no dependent bound looks "moved" by rounding.
        auto nu2 = z_.head(ne);  // z_ is free until the multipliers below
        S.noalias() = Ef.transpose() * Ef;
        {
          Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt_S(S);
          if (llt_S.info() != Eigen::Success) return QpStatus::not_positive_definite;
          nu2.noalias() = Ef.transpose() * pf;
          llt_S.solveInPlace(nu2);
        }
        pf.noalias() -= Ef * nu2;
      } else {
        pf = -t;
      }
      for (Eigen::Index a = 0; a < nf; ++a) p_[free_[static_cast<std::size_t>(a)]] = pf[a];
    }

    if (at_working_set_minimum || p_.cwiseAbs().maxCoeff() <= step_tol) {
      // At the subproblem's optimum: bound multipliers z = H x - g + E nu on W, with nu
      // the multipliers of E (from the Schur complement: S nu = -E_F^T H_FF^{-1} c_F).
      z_.noalias() = H * x;
      z_ -= g;
      if (ne > 0) z_.noalias() += E * nu_.head(ne);
      int worst = -1;
      double worst_value = -grad_scale;
      for (int i = 0; i < n_; ++i) {
        const int a = active_[static_cast<std::size_t>(i)];
        if (a == 0 || separable_[static_cast<std::size_t>(i)]) continue;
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
    for (Eigen::Index f = 0; f < nf; ++f) {
      const int i = free_[static_cast<std::size_t>(f)];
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
