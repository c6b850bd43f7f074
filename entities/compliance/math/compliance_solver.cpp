#include "compliance/math/compliance_solver.hpp"

#include "compliance/math/weak_joints.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace sotvsa::compliance {

const char* describe(ComplianceStatus status) {
  switch (status) {
    case ComplianceStatus::ok: return "ok";
    case ComplianceStatus::not_optimal:
      return "an active-set QP reached its iteration limit: its feasible iterate is used (not proven optimal)";
    case ComplianceStatus::not_finite_input: return "a non-finite input (support Jacobian, task Jacobian or reference): Gamma held";
    case ComplianceStatus::under_constrained_support:
      return "under-constrained support: rank(S Z) < nz, the locked robot can still move and its compliance is "
             "unbounded; Gamma held (give a flat foot: 6 support rows)";
    case ComplianceStatus::solver_failed: return "the bounded LS failed (Hessian not positive definite): Gamma held";
    case ComplianceStatus::not_finite_result: return "the solution is not finite: Gamma held";
  }
  return "?";
}

namespace {
std::vector<int> level_rows(const std::vector<TaskVech>& tasks) {
  std::vector<int> rows;
  for (const auto& t : tasks) rows.push_back(t.rows());
  return rows;
}
}  // namespace

ComplianceSolver::ComplianceSolver(int nv, int na, int ns, std::vector<TaskVech> tasks, ComplianceSettings settings)
    : nv_(nv), na_(na), ns_(ns), tasks_(std::move(tasks)), settings_(settings), lifting_(nv, na, ns),
      single_support_(nv, na, nv - na), hierarchy_(na, level_rows(tasks_), settings.rank_tolerance),
      cascade_(na, settings.regularization), lm_(nv, na, tasks_, settings.lm),
      newton_(na, tasks_, settings.newton), misses_(na, tasks_, settings.misses) {
  if (tasks_.empty()) throw std::invalid_argument("the compliance solver needs at least one task");
  if (!(settings.damping >= 0)) throw std::invalid_argument("damping must be >= 0");
  if (!(settings.weak_joint_threshold >= 0 && settings.weak_joint_threshold < 1))
    throw std::invalid_argument("weak_joint_threshold must be in [0, 1) (a fraction of a level's strongest joint's reach), got " +
                                std::to_string(settings.weak_joint_threshold));
  for (const auto& t : tasks_) {
    lifted_.emplace_back(Eigen::MatrixXd::Zero(t.m(), na));
    weighted_.emplace_back(Eigen::MatrixXd::Zero(t.m(), na));
    achieved_.emplace_back(Eigen::MatrixXd::Zero(t.m(), t.m()));
    Cv_.emplace_back(Eigen::MatrixXd::Zero(t.rows(), na));
    v_.emplace_back(Eigen::VectorXd::Zero(t.rows()));
  }
  single_support_jacobian_.setZero(nv - na, nv);
  zeros_.setZero(na);
  infinite_.setConstant(na, std::numeric_limits<double>::infinity());
  limit_offset_ = zeros_;
  limit_slope_ = infinite_;
  over_deflected_.setConstant(na, false);
  set_stiffness_range(Eigen::VectorXd::Constant(na, 1.0), Eigen::VectorXd::Constant(na, 1e6));
  Gamma_ = Gamma_ref_;
  candidate_ = Gamma_ref_;
  second_ = Gamma_ref_;
}

void ComplianceSolver::set_bounds(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  if (lo.size() != na_ || hi.size() != na_)
    throw std::invalid_argument("compliance bounds need " + std::to_string(na_) + " entries each, got " +
                                std::to_string(lo.size()) + " and " + std::to_string(hi.size()));
  for (int j = 0; j < na_; ++j)
    if (!(lo[j] >= 0 && lo[j] <= hi[j] && std::isfinite(hi[j])))
      throw std::invalid_argument("compliance bounds of joint " + std::to_string(j) + " must satisfy 0 <= min <= max < inf, got [" +
                                  std::to_string(lo[j]) + ", " + std::to_string(hi[j]) + "]");
  lo_ = lo;
  hi_ = hi;
  hi_solve_ = hi;
  if (reference_is_default_) Gamma_ref_ = 0.5 * (lo_ + hi_);  // mid-range follows the bounds until set
}

void ComplianceSolver::set_stiffness_range(const Eigen::VectorXd& K_min, const Eigen::VectorXd& K_max) {
  if (K_min.size() != na_ || K_max.size() != na_)
    throw std::invalid_argument("stiffness ranges need " + std::to_string(na_) + " entries each, got " +
                                std::to_string(K_min.size()) + " and " + std::to_string(K_max.size()));
  for (int j = 0; j < na_; ++j)
    if (!(K_min[j] > 0 && K_min[j] <= K_max[j]))
      throw std::invalid_argument("stiffness range of joint " + std::to_string(j) + " must satisfy 0 < K_min <= K_max, got [" +
                                  std::to_string(K_min[j]) + ", " + std::to_string(K_max[j]) + "]");
  set_bounds(K_max.cwiseInverse(), K_min.cwiseInverse());  // K_max = inf: a joint that can lock
}

void ComplianceSolver::set_deflection_limit(const Eigen::VectorXd& deflection_max) {
  if (deflection_max.size() != na_)
    throw std::invalid_argument("the deflection limit needs " + std::to_string(na_) + " entries, got " +
                                std::to_string(deflection_max.size()));
  for (int j = 0; j < na_; ++j)
    if (!(deflection_max[j] > 0))
      throw std::invalid_argument("the deflection limit of joint " + std::to_string(j) + " must be > 0 (+inf: none), got " +
                                  std::to_string(deflection_max[j]));
  limit_offset_ = zeros_;
  limit_slope_ = deflection_max;
}

void ComplianceSolver::set_torque_at_deflection_limit(const Eigen::VectorXd& offset, const Eigen::VectorXd& slope) {
  if (offset.size() != na_ || slope.size() != na_)
    throw std::invalid_argument("the torque at the deflection limit needs " + std::to_string(na_) +
                                " offsets and slopes, got " + std::to_string(offset.size()) + " and " +
                                std::to_string(slope.size()));
  for (int j = 0; j < na_; ++j)
    if (!(slope[j] > 0) || !std::isfinite(offset[j]))
      throw std::invalid_argument("the torque at joint " + std::to_string(j) +
                                  "'s deflection limit needs a finite offset and a slope > 0 (+inf: no limit), got " +
                                  std::to_string(offset[j]) + " + " + std::to_string(slope[j]) + " K");
  limit_offset_ = offset;
  limit_slope_ = slope;
}

void ComplianceSolver::set_reference(const Eigen::VectorXd& Gamma_ref) {
  if (Gamma_ref.size() != na_)
    throw std::invalid_argument("Gamma_ref needs " + std::to_string(na_) + " entries, got " + std::to_string(Gamma_ref.size()));
  if (!Gamma_ref.allFinite()) throw std::invalid_argument("Gamma_ref must be finite");
  Gamma_ref_ = Gamma_ref;
  reference_is_default_ = false;
}

void ComplianceSolver::build_levels(const std::vector<const Eigen::MatrixXd*>& gamma_ref) noexcept {
  weak_joints_dropped_ = 0;
  for (std::size_t k = 0; k < tasks_.size(); ++k) {
    tasks_[k].build_rows(lifted_[k], Cv_[k]);
    tasks_[k].build_target(*gamma_ref[k], v_[k]);
    // before the analysis: a dropped joint is outside the level's row space too
    weak_joints_dropped_ += drop_weak_joints(Cv_[k], settings_.bounded ? lo_ : zeros_,
                                             settings_.bounded ? hi_solve_ : infinite_,
                                             settings_.weak_joint_threshold);
  }
}

bool ComplianceSolver::solve_linear(Eigen::VectorXd& Gamma) noexcept {
  hierarchy_.analyse(Cv_);
  if (!settings_.bounded) {
    hierarchy_.solve(Cv_, v_, Gamma_ref_, settings_.damping, Gamma);
    return true;
  }
  const QpStatus s = cascade_.solve(hierarchy_, Cv_, v_, lo_, hi_solve_, Gamma_ref_, Gamma);
  if (s == QpStatus::not_positive_definite) return false;
  if (s == QpStatus::iteration_limit) status_ = ComplianceStatus::not_optimal;
  return true;
}

bool ComplianceSolver::run_hyperstatic(const std::vector<const Eigen::MatrixXd*>& J, const Eigen::VectorXd& lo,
                                       const Eigen::VectorXd& hi, Eigen::VectorXd& Gamma, HyperstaticMethod method,
                                       int lm_iterations, double lm_cost_tolerance) noexcept {
  bool converged;
  if (method == HyperstaticMethod::newton) {
    converged = newton_.solve(lifting_, J, v_, lo, hi, Gamma);
    hyperstatic_iterations_ = newton_.iterations();
    hyperstatic_cost_ = newton_.cost();
  } else {
    converged = lm_.solve(lifting_, J, v_, lo, hi, Gamma, lm_iterations, lm_cost_tolerance);
    hyperstatic_iterations_ = lm_.iterations();
    hyperstatic_cost_ = lm_.cost();
  }
  return converged;
}

// A cold hyperstatic solve from candidate_ (the one-foot solution if started, else
// Gamma_ref) and, with second_start, from Gamma_ref too; leaves the kept Gamma in
// candidate_ and the lifting at it.
void ComplianceSolver::solve_cold(const std::vector<const Eigen::MatrixXd*>& J, const Eigen::VectorXd& lo,
                                  const Eigen::VectorXd& hi, bool started) noexcept {
  const HyperstaticMethod lm = HyperstaticMethod::levenberg_marquardt;
  // A box down to 0 (joints that can lock) makes K span twelve decades from the floor up;
  // there the basin LM ends in depends on its whole path to the floor (a hand-off after
  // fewer steps ended higher on 11 % of random problems, README): run it as before.
  const bool can_lock = (lo.array() <= 0).any();
  // `descend` from candidate_, and with second_start from Gamma_ref too: two starts, two
  // first-order points, the lower cost kept in candidate_ (with its convergence, cost and
  // iterations).
  auto keep_the_better_start = [&](auto descend) {
    lm_converged_ = descend(candidate_);
    if (!(settings_.second_start && started)) return;
    const double first_cost = hyperstatic_cost_;
    const int first_iterations = hyperstatic_iterations_;
    second_ = Gamma_ref_.cwiseMax(lo_).cwiseMin(hi_solve_);
    const bool converged = descend(second_);
    if (hyperstatic_cost_ < first_cost) {
      candidate_ = second_;
      lm_converged_ = converged;
    } else {
      hyperstatic_cost_ = first_cost;
      hyperstatic_iterations_ = first_iterations;
    }
  };
  if (settings_.hyperstatic == HyperstaticMethod::newton && settings_.cold == ColdStart::newton_from_each_start &&
      !can_lock) {
    // Far from a solution LM's convex Gauss-Newton model is the robust one (Newton alone
    // from these starts can end on another first-order point of an achievable target);
    // after a few of its steps, the start's basin is found and Newton converges there.
    const int n_lm = std::max(settings_.cold_lm_iterations, 0);
    const double handoff = std::max(settings_.cold_lm_handoff, 0.0);
    keep_the_better_start([&](Eigen::VectorXd& Gamma) {
      run_hyperstatic(J, lo, hi, Gamma, lm, n_lm, handoff);
      const int lm_iterations = hyperstatic_iterations_;
      const bool converged = run_hyperstatic(J, lo, hi, Gamma, HyperstaticMethod::newton);
      hyperstatic_iterations_ += lm_iterations;
      return converged;
    });
    return;
  }
  // Cold, far from a solution, LM's Gauss-Newton model is the robust one (it finds the
  // global fit of an achievable target from these starts, where Newton alone can end
  // on another first-order point); Newton then finishes from the better end.
  keep_the_better_start([&](Eigen::VectorXd& Gamma) { return run_hyperstatic(J, lo, hi, Gamma, lm); });
  if (settings_.hyperstatic == HyperstaticMethod::newton) {
    const int lm_iterations = hyperstatic_iterations_;
    lm_converged_ = run_hyperstatic(J, lo, hi, candidate_, HyperstaticMethod::newton);
    hyperstatic_iterations_ += lm_iterations;
  }
}

ComplianceStatus ComplianceSolver::solve(const Eigen::MatrixXd& JS, const std::vector<const Eigen::MatrixXd*>& J,
                                         const std::vector<const Eigen::MatrixXd*>& gamma_ref,
                                         const Eigen::VectorXd* torque) noexcept {
  status_ = ComplianceStatus::ok;
  const bool warm = warm_;
  warm_ = false;  // set again below by a good hyperstatic solve
  warm_started_ = false;
  if (J.size() != tasks_.size() || gamma_ref.size() != tasks_.size()) return fail(ComplianceStatus::not_finite_input);
  for (std::size_t k = 0; k < tasks_.size(); ++k)
    if (!J[k]->allFinite() || !gamma_ref[k]->allFinite()) return fail(ComplianceStatus::not_finite_input);
  // The torque bound: K_j >= (|tau_j| - c_j) / s_j, i.e. Gamma_j <= s_j / (|tau_j| - c_j), the
  // spring's torque at its deflection limit c_j + s_j K_j (c = 0, s = delta_max: linear).
  hi_solve_ = hi_;
  over_deflected_.setConstant(false);
  torque_bounded_ = 0;
  if (torque) {
    if (torque->size() != na_ || !torque->allFinite()) return fail(ComplianceStatus::not_finite_input);
    for (int j = 0; j < na_; ++j) {
      const double t = std::abs((*torque)[j]) - limit_offset_[j];
      if (!(t > 0) || !std::isfinite(limit_slope_[j])) continue;
      const double cap = limit_slope_[j] / t;
      if (cap >= hi_[j]) continue;
      ++torque_bounded_;
      over_deflected_[j] = cap < lo_[j];
      hi_solve_[j] = std::max(cap, lo_[j]);
    }
  }
  const SupportKind kind = lifting_.compute(JS);
  if (kind == SupportKind::not_finite) return fail(ComplianceStatus::not_finite_input);
  if (kind == SupportKind::under_constrained) return fail(ComplianceStatus::under_constrained_support);

  if (kind == SupportKind::isostatic) {
    for (std::size_t k = 0; k < tasks_.size(); ++k) lifting_.lift(*J[k], lifted_[k]);
    build_levels(gamma_ref);
    if (!solve_linear(candidate_)) return fail(ComplianceStatus::solver_failed);
  } else if (settings_.warm_start && warm) {  // hyperstatic, from the previous solve
    warm_started_ = true;
    for (std::size_t k = 0; k < tasks_.size(); ++k) tasks_[k].build_target(*gamma_ref[k], v_[k]);
    candidate_ = Gamma_;
    const Eigen::VectorXd& lo = settings_.bounded ? lo_ : zeros_;
    const Eigen::VectorXd& hi = settings_.bounded ? hi_solve_ : infinite_;
    lm_converged_ = run_hyperstatic(J, lo, hi, candidate_, settings_.hyperstatic);
    for (std::size_t k = 0; k < tasks_.size(); ++k)  // C(Gamma), as the solver left it
      lifted_[k] = settings_.hyperstatic == HyperstaticMethod::newton ? newton_.lifted(static_cast<int>(k))
                                                                      : lm_.lifted(static_cast<int>(k));
  } else {  // hyperstatic, cold: from the solution on the first foot alone
    const int nb = nv_ - na_;
    bool started = false;
    if (nb > 0) {
      single_support_jacobian_ = JS.topRows(nb);
      if (single_support_.compute(single_support_jacobian_) == SupportKind::isostatic) {
        for (std::size_t k = 0; k < tasks_.size(); ++k) single_support_.lift(*J[k], lifted_[k]);
        build_levels(gamma_ref);
        started = solve_linear(candidate_);
      }
    }
    if (!started) {
      candidate_ = Gamma_ref_.cwiseMax(lo_).cwiseMin(hi_solve_);
      for (std::size_t k = 0; k < tasks_.size(); ++k) tasks_[k].build_target(*gamma_ref[k], v_[k]);
    }
    solve_cold(J, settings_.bounded ? lo_ : zeros_, settings_.bounded ? hi_solve_ : infinite_, started);
    lifting_.set_hyperstatic_compliance(candidate_);
    for (std::size_t k = 0; k < tasks_.size(); ++k) lifting_.lift(*J[k], lifted_[k]);  // C(Gamma)
  }
  if (!candidate_.allFinite()) return fail(ComplianceStatus::not_finite_result);
  Gamma_ = candidate_;
  warm_ = kind == SupportKind::hyperstatic;
  for (std::size_t k = 0; k < tasks_.size(); ++k) {
    weighted_[k] = lifted_[k] * Gamma_.asDiagonal();
    achieved_[k].noalias() = weighted_[k] * lifted_[k].transpose();
  }
  misses_.evaluate(lifted_, achieved_, gamma_ref, Gamma_, settings_.bounded ? lo_ : zeros_,
                   settings_.bounded ? hi_solve_ : infinite_);
  return status_;
}

}  // namespace sotvsa::compliance
