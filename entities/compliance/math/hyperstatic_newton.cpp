#include "compliance/math/hyperstatic_newton.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>

namespace sotvsa::compliance {

const char* describe(NewtonStop stop) {
  switch (stop) {
    case NewtonStop::stationary: return "a first-order point of the box problem (the best residual nearby)";
    case NewtonStop::exact_fit: return "the reference is reached";
    case NewtonStop::rounding: return "no decrease left above rounding";
    case NewtonStop::iteration_limit: return "iteration limit (the best iterate is used)";
  }
  return "?";
}

namespace {
// The damping's floor and ceiling, relative to the largest diagonal of Jr^T Jr: the floor
// keeps the model's Hessian definite on joints no task sees (their rows are zero), far
// below what would slow Newton's convergence; beyond the ceiling no step decreases the
// cost: a stationary point to rounding.
constexpr double kDampingFloor = 1e-10, kDampingCeiling = 1e16;
constexpr double kExtrapolateRatio = 1.1;
constexpr int kMaxExtrapolations = 8;
}  // namespace

HyperstaticNewton::HyperstaticNewton(int na, const std::vector<TaskVech>& tasks, NewtonSettings settings)
    : na_(na), settings_(settings), residual_(na, tasks), qp_(na) {
  for (const auto& t : tasks) {
    R_.emplace_back(Eigen::MatrixXd::Zero(t.m(), t.m()));
    RC_.emplace_back(Eigen::MatrixXd::Zero(t.m(), na));
  }
  for (Eigen::MatrixXd* m : {&A_, &B_, &Q_, &W_, &Hqp_, &check_}) m->setZero(na, na);
  no_equalities_.resize(na, 0);
  for (Eigen::VectorXd* x : {&g_, &gqp_, &trial_, &floor_lo_, &K_, &d_}) x->setZero(na);
}

// The gradient Jr^T r and the exact Hessian at Gamma, from what evaluate(Gamma) left.
void HyperstaticNewton::build_model(SupportLifting& lifting, const Eigen::VectorXd& Gamma) noexcept {
  const Eigen::MatrixXd& Jr = residual_.jacobian();
  const Eigen::VectorXd& r = residual_.residual();
  A_.noalias() = Jr.transpose() * Jr;
  scale_ = A_.diagonal().maxCoeff() + 1e-300;
  B_ = A_;
  g_.noalias() = Jr.transpose() * r;
  // W = K H (H^T K H)^{-1} H^T K
  K_ = Gamma.cwiseInverse();
  lifting.hyperstatic_coupling(W_);
  Q_.setZero();
  Eigen::Index row = 0;
  for (std::size_t k = 0; k < R_.size(); ++k) {
    const Eigen::Index n = residual_.rows(k).rows();
    const auto C = residual_.lifted(k);
    residual_.task(k).dual_matrix(r.segment(row, n), R_[k]);
    RC_[k].noalias() = R_[k] * C;
    Q_.noalias() += C.transpose() * RC_[k];
    row += n;
  }
  B_.array() += 2 * W_.array() * Q_.array();
  B_.diagonal().array() -= 2 * K_.array() * Q_.diagonal().array();
}

double HyperstaticNewton::derivatives(SupportLifting& lifting, const std::vector<const Eigen::MatrixXd*>& J,
                                      const std::vector<Eigen::VectorXd>& v, const Eigen::VectorXd& Gamma) noexcept {
  residual_.prepare(lifting, J);
  cost_ = evaluate(lifting, v, Gamma);
  build_model(lifting, Gamma);
  return cost_;
}

// The model under-predicted the decrease (rho > 1.1; a cost like a + b/Gamma_j toward a
// bound gives Newton's step Gamma_j/2 and rho = 4/3 at every step): from the accepted
// Gamma_0 + d, try Gamma_0 + 2 d, + 4 d, ... (each projected on the box) while the cost falls.
void HyperstaticNewton::extrapolate(SupportLifting& lifting, const std::vector<Eigen::VectorXd>& v, const Eigen::VectorXd& hi,
                                    Eigen::VectorXd& Gamma) noexcept {
  bool at_gamma = true;  // evaluate()'s state (C, Jr, r) is that of Gamma
  for (int k = 0; k < kMaxExtrapolations; ++k) {
    trial_ = (Gamma + d_).cwiseMax(floor_lo_).cwiseMin(hi);
    if (trial_ == Gamma) break;
    const double c = evaluate(lifting, v, trial_);
    if (!(c < cost_)) {
      at_gamma = false;
      break;
    }
    d_ = 2 * (trial_ - Gamma);
    Gamma = trial_;
    cost_ = c;
  }
  if (!at_gamma) cost_ = evaluate(lifting, v, Gamma);
}

bool HyperstaticNewton::solve(SupportLifting& lifting, const std::vector<const Eigen::MatrixXd*>& J,
                              const std::vector<Eigen::VectorXd>& v, const Eigen::VectorXd& lo,
                              const Eigen::VectorXd& hi, Eigen::VectorXd& Gamma) noexcept {
  residual_.prepare(lifting, J);
  floor_lo_ = lo.cwiseMax(kHyperstaticComplianceFloor);
  Gamma = Gamma.cwiseMax(floor_lo_).cwiseMin(hi);
  evaluations_ = 0;
  double f0 = 0;  // the cost of Gamma = 0: the scale of an exact fit
  for (const auto& x : v) f0 += 0.5 * x.squaredNorm();
  cost_ = evaluate(lifting, v, Gamma);
  build_model(lifting, Gamma);
  double mu = settings_.initial_damping * scale_;
  // Which model the step comes from: Gauss-Newton's (Jr^T Jr, convex, right far from a
  // solution or with a small residual) or the full Hessian's; after each trial the one
  // whose predicted decrease was nearer the actual one (NL2SOL's adaptive choice).
  bool full = false;
  stop_ = NewtonStop::iteration_limit;
  bool done = false;
  for (iterations_ = 0; iterations_ < settings_.max_iterations && !done; ++iterations_) {
    // The stopping rule, at the current (best) iterate.
    if (cost_ <= settings_.exact_fit * f0) {
      stop_ = NewtonStop::exact_fit;
      break;
    }
    double stationarity = 0;  // max_j |Gamma_j (projected gradient)_j|: units of the cost
    for (int j = 0; j < na_; ++j) {
      const double gj = g_[j];
      if ((Gamma[j] <= floor_lo_[j] && gj > 0) || (Gamma[j] >= hi[j] && gj < 0)) continue;
      stationarity = std::max(stationarity, std::abs(Gamma[j] * gj));
    }
    if (stationarity <= settings_.stationarity_tolerance * cost_) {
      stop_ = NewtonStop::stationary;
      break;
    }
    bool switched = false;  // the model switched once in this iteration
    for (;;) {  // a step the cost accepts, or none left
      // The model on the free variables (projected Newton, Bertsekas 1982): a variable on
      // a bound that its gradient presses against stays there, decoupled, so that the
      // curvature toward the bounds (often negative with a large residual) asks no
      // damping of the free ones; if the gradient changes sign it is free next time.
      Hqp_ = full ? B_ : A_;
      for (int j = 0; full && j < na_; ++j) {
        if (!((Gamma[j] <= floor_lo_[j] && g_[j] > 0) || (Gamma[j] >= hi[j] && g_[j] < 0))) continue;
        const double bjj = std::max(Hqp_(j, j), 0.0) + scale_;
        Hqp_.row(j).setZero();
        Hqp_.col(j).setZero();
        Hqp_(j, j) = bjj;
      }
      Hqp_.diagonal().array() += mu;
      check_ = Hqp_;
      Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(check_);  // is the damped model convex?
      if (llt.info() != Eigen::Success) {
        mu = std::max(4 * mu, 1e-6 * scale_);
        if (mu > kDampingCeiling * scale_) {
          stop_ = NewtonStop::rounding;
          done = true;
          break;
        }
        continue;
      }
      // min g^T d + 1/2 d^T (B + mu I) d over the box, in x = Gamma + d
      gqp_.noalias() = Hqp_ * Gamma;
      gqp_ -= g_;
      trial_ = Gamma;
      qp_.solve(Hqp_, gqp_, floor_lo_, hi, no_equalities_, trial_, iterations_ > 0);
      d_ = trial_ - Gamma;
      if (d_.cwiseAbs().maxCoeff() <= 1e-13 * Gamma.cwiseAbs().maxCoeff()) {
        stop_ = NewtonStop::rounding;
        done = true;
        break;
      }
      gqp_.noalias() = B_ * d_;  // (the QP's g is used up)
      const double gd = g_.dot(d_), dBd = d_.dot(gqp_);
      gqp_.noalias() = A_ * d_;
      const double dAd = d_.dot(gqp_);
      const double predicted_full = -(gd + 0.5 * dBd), predicted_gn = -(gd + 0.5 * dAd);
      const double predicted = full ? predicted_full : predicted_gn;
      const double trial_cost = evaluate(lifting, v, trial_);
      const double actual = cost_ - trial_cost;
      const double rho = predicted > 0 ? actual / predicted : -1;
      const bool was_full = full;
      full = std::abs(actual - predicted_full) < std::abs(actual - predicted_gn);
      if (actual > 0 && rho > 1e-4) {
        const bool negligible = actual <= 1e-15 * cost_;
        Gamma = trial_;
        cost_ = trial_cost;
        if (settings_.extrapolate && rho > kExtrapolateRatio && !negligible) extrapolate(lifting, v, hi, Gamma);
        build_model(lifting, Gamma);
        // the damping as a trust region's radius (Nocedal & Wright, Alg. 4.1): smaller
        // after a step the model predicted well, larger after a poor one
        if (rho > 0.75) mu = std::max(mu / 10, kDampingFloor * scale_);
        else if (rho < 0.25) mu = std::max(2 * mu, 1e-8 * scale_);
        if (negligible) {
          stop_ = NewtonStop::rounding;
          done = true;
        }
        break;
      }
      // A rejected step: if the other model predicted it better, retry with that one at
      // the same damping (NL2SOL's model switch before a smaller trust region).
      if (full != was_full && !switched && settings_.retry_other_model) {
        switched = true;
        continue;
      }
      mu = std::max(4 * mu, 1e-8 * scale_);
      if (mu > kDampingCeiling * scale_) {  // no descent left: a (box-)stationary point
        stop_ = NewtonStop::rounding;
        done = true;
        break;
      }
    }
  }
  // Leave lifted() (the caller's view of C) at the solution; lifting.lift() is not.
  cost_ = evaluate(lifting, v, Gamma);
  return stop_ != NewtonStop::iteration_limit;
}

}  // namespace sotvsa::compliance
