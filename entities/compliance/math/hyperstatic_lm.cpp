#include "compliance/math/hyperstatic_lm.hpp"

#include <algorithm>
#include <cmath>

namespace sotvsa::compliance {

HyperstaticLm::HyperstaticLm(int nv, int na, const std::vector<TaskVech>& tasks, LmSettings settings)
    : na_(na), settings_(settings), residual_(na, tasks), qp_(na), g_(na) {
  (void)nv;
  JtJ_.setZero(na, na);
  A_.setZero(na, na);
  no_equalities_.resize(na, 0);
  step_.setZero(na);
  trial_.setZero(na);
  floor_lo_.setZero(na);
}

bool HyperstaticLm::solve(SupportLifting& lifting, const std::vector<const Eigen::MatrixXd*>& J,
                          const std::vector<Eigen::VectorXd>& v, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                          Eigen::VectorXd& Gamma, int max_iterations, double cost_tolerance) noexcept {
  const int cap = max_iterations >= 0 ? max_iterations : settings_.max_iterations;
  const double tolerance = cost_tolerance >= 0 ? cost_tolerance : settings_.cost_tolerance;
  residual_.prepare(lifting, J);
  floor_lo_ = lo.cwiseMax(kHyperstaticComplianceFloor);
  Gamma = Gamma.cwiseMax(floor_lo_).cwiseMin(hi);
  cost_ = residual_.evaluate(lifting, v, Gamma);
  double mu = -1;
  bool converged = false;
  for (iterations_ = 0; iterations_ < cap; ++iterations_) {
    const Eigen::MatrixXd& Jr = residual_.jacobian();
    A_.noalias() = Jr.transpose() * Jr;
    const double scale = A_.diagonal().maxCoeff() + 1e-300;
    if (mu < 0) mu = settings_.initial_damping * scale;
    // The linearised LS in x = Gamma + d: min 1/2 ||Jr (x - Gamma) + r||^2 + mu/2 ||x - Gamma||^2
    // over the box, i.e. H = A + mu I, g = A Gamma - Jr^T r + mu Gamma.
    step_.noalias() = A_ * Gamma;
    step_.noalias() -= Jr.transpose() * residual_.residual();
    JtJ_ = A_;  // Jr^T Jr at Gamma (a trial's evaluate() overwrites Jr)
    bool accepted = false;
    while (!accepted) {
      A_ = JtJ_;
      A_.diagonal().array() += mu;
      g_ = step_ + mu * Gamma;
      trial_ = Gamma;
      qp_.solve(A_, g_, floor_lo_, hi, no_equalities_, trial_, iterations_ > 0);
      const double moved = (trial_ - Gamma).cwiseAbs().maxCoeff();
      if (moved <= settings_.step_tolerance * Gamma.cwiseAbs().maxCoeff()) {
        converged = true;
        break;
      }
      const double trial_cost = residual_.evaluate(lifting, v, trial_);
      if (trial_cost < cost_) {
        // a decrease below settings_.cost_tolerance of the cost: converged (the target
        // may be unreachable, and the last digits are not worth iterations)
        if (cost_ - trial_cost <= tolerance * cost_) converged = true;
        Gamma = trial_;
        cost_ = trial_cost;
        mu = std::max(mu / 3, 1e-300);
        accepted = true;
        if (converged) break;
      } else {
        mu *= 4;
        if (mu > 1e16 * scale) {
          converged = true;  // no descent left: a (box-)stationary point
          break;
        }
      }
    }
    if (converged) break;
  }
  // Leave lifted() (the caller's view of C) at the solution; lifting.lift() is not.
  cost_ = residual_.evaluate(lifting, v, Gamma);
  return converged;
}

}  // namespace sotvsa::compliance
