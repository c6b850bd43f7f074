// Operational-space inverse compliance (paper sec. II-C, corrected in compliance.md): from
// task-space compliance references gamma_k* in priority order, the joint compliances
// Gamma (na) of a robot standing on rigid supports; K = 1/Gamma is what the joint MPCs track.
//
// What it is for: the whole-body stage of the two-stage controller. Each tick:
//   1. the support lifting J_{k|S} = J_k Z (S Z)^{-1} (support_lifting.hpp), refused if
//      the support is under-constrained;
//   2. each task's rows Cv_k and target v_k = vech_w(T_k gamma_k* T_k) (task_vech.hpp);
//   3. isostatic: the strict hierarchy, with the box [1/K_max, 1/K_min] as a cascade of
//      QPs (bounded_cascade.hpp) or without bounds in the null-space form
//      (null_space_hierarchy.hpp); hyperstatic (two feet): Newton with the exact Hessian
//      on the stacked levels (hyperstatic_newton.hpp) from the previous solve; cold (the
//      first solve, or after one that was not hyperstatic), Levenberg-Marquardt
//      (hyperstatic_lm.hpp) from the one-foot solution and from Gamma_ref, then Newton
//      from the better;
//   4. the achieved gamma_k = J_{k|S} D_Gamma J_{k|S}^T (or C D C^T), for logging and the
//      MPC references.
//
// The one idea: compliance, not stiffness, is the unknown, because it is linear in the
// task compliance and finite for a rigid joint; everything else is small dense LS.
//
// Model/Data: the sizes (nv, na, ns, the tasks) are fixed at construction, which throws
// std::invalid_argument on bad sizes; solve() writes into preallocated storage, throws
// nothing and, if it cannot produce a finite answer, keeps the previous Gamma and says why.
#pragma once

#include "compliance/math/bounded_cascade.hpp"
#include "compliance/math/compliance_misses.hpp"
#include "compliance/math/hyperstatic_lm.hpp"
#include "compliance/math/hyperstatic_newton.hpp"
#include "compliance/math/null_space_hierarchy.hpp"
#include "compliance/math/support_lifting.hpp"
#include "compliance/math/task_vech.hpp"

#include <Eigen/Core>

#include <vector>

namespace sotvsa::compliance {

enum class HyperstaticMethod {
  newton,              // exact Hessian, fit for the large residual of unreachable references
  levenberg_marquardt  // Gauss-Newton's model: the method before; kept as a reference
};

// How a cold hyperstatic solve (no previous solve to start from) is run.
enum class ColdStart {
  // From each start (the one-foot solution, Gamma_ref): a few LM steps (Gauss-Newton's
  // convex model, robust far away), then Newton to a first-order point; the lower cost.
  newton_from_each_start,
  // The method before: LM to its cap (or its rule) from each start, Newton from the better.
  lm_then_newton
};

struct ComplianceSettings {
  bool bounded = true;           // the box [Gamma_min, Gamma_max]; false: plain hierarchy
  double damping = 0;            // unbounded hierarchy only: lambda on every level's step
  double rank_tolerance = 1e-8;  // absolute, times ||Cv_k||_2 (sec. 10, step 4)
  double regularization = 1e-8;  // bounded: eps_k = regularization ||Cv_k||_2^2
  // One support (and a cold two-feet start): a joint whose reach on a level is below this
  // fraction of the level's strongest joint's does not take part in it (weak_joints.hpp);
  // 0: every joint counts, and one whose effect is zero up to rounding is decided by rounding
  double weak_joint_threshold = 0;
  HyperstaticMethod hyperstatic = HyperstaticMethod::newton;
  LmSettings lm;                 // hyperstatic support, levenberg_marquardt
  NewtonSettings newton;         // hyperstatic support, newton
  // Hyperstatic, cold: also run from Gamma_ref (clipped) and keep the lower cost; the
  // problem is not convex and one start can end in a local minimum on a bound.
  bool second_start = true;
  ColdStart cold = ColdStart::newton_from_each_start;
  // newton_from_each_start: LM's steps before Newton's, at most, and the hand-off when an
  // LM step lowers the cost by less than this (relative): Gauss-Newton has slowed down
  int cold_lm_iterations = 100;
  double cold_lm_handoff = 3e-5;
  // Hyperstatic: start from the previous solve's Gamma when it was also hyperstatic and
  // succeeded (one start: the references and the posture move little per tick).
  bool warm_start = true;
  MissSettings misses;  // when an axis counts as missed (misses())
};

enum class ComplianceStatus {
  ok,
  not_optimal,  // a QP hit its iteration limit: the (feasible, improved) iterate is used
  not_finite_input,
  under_constrained_support,
  solver_failed,
  not_finite_result
};
const char* describe(ComplianceStatus status);

class ComplianceSolver {
public:
  // nv velocities (nv - na unactuated), na joints, ns support rows, tasks in priority
  // order (highest first). Bounds default to K in [1, 1e6] N m/rad, Gamma_ref to the
  // middle of the compliance range (it follows the bounds until set_reference()).
  ComplianceSolver(int nv, int na, int ns, std::vector<TaskVech> tasks, ComplianceSettings settings = {});

  int nv() const { return nv_; }
  int na() const { return na_; }
  int ns() const { return ns_; }
  int tasks() const { return static_cast<int>(tasks_.size()); }
  const TaskVech& task(int k) const { return tasks_[static_cast<std::size_t>(k)]; }
  const ComplianceSettings& settings() const { return settings_; }

  // Throw std::invalid_argument on sizes or values (0 <= min <= max, max may be +inf
  // only without bounds; Gamma_ref finite).
  void set_bounds(const Eigen::VectorXd& Gamma_min, const Eigen::VectorXd& Gamma_max);
  void set_reference(const Eigen::VectorXd& Gamma_ref);
  // The stiffness range of the VSAs: Gamma in [1/K_max, 1/K_min].
  void set_stiffness_range(const Eigen::VectorXd& K_min, const Eigen::VectorXd& K_max);
  // The spring's deflection limit delta_max (rad, > 0; +inf: none) of each joint, for a
  // linear spring: a solve given the joint torques tau keeps K_j >= |tau_j| / delta_max_j
  // (Gamma_j <= delta_max_j / |tau_j|), so that the spring carries tau_j within its
  // deflection limit. The same as set_torque_at_deflection_limit(0, delta_max).
  void set_deflection_limit(const Eigen::VectorXd& deflection_max);
  // The exact bound for a nonlinear spring (docs/compliance.md sec. 12): the torque joint j's
  // spring carries at its deflection limit, affine in its stiffness at zero deflection,
  // offset_j + slope_j K_j (slope > 0, +inf: no limit). A solve given tau keeps
  // K_j >= (|tau_j| - offset_j) / slope_j (Gamma_j <= slope_j / (|tau_j| - offset_j)): at the
  // bound the spring carries |tau_j| at exactly its limit. A torque within offset_j bounds nothing.
  void set_torque_at_deflection_limit(const Eigen::VectorXd& offset, const Eigen::VectorXd& slope);
  const Eigen::VectorXd& torque_at_limit_offset() const { return limit_offset_; }
  const Eigen::VectorXd& torque_at_limit_slope() const { return limit_slope_; }
  const Eigen::VectorXd& lower_bound() const { return lo_; }
  const Eigen::VectorXd& upper_bound() const { return hi_; }
  // The upper bound the last solve used: upper_bound() lowered to slope / (|tau| - offset) by
  // the torques, never below lower_bound() (a torque that even K_max carries beyond delta_max
  // leaves that joint at K_max: torque_beyond_stiffest(j)).
  const Eigen::VectorXd& solve_upper_bound() const { return hi_solve_; }
  bool torque_beyond_stiffest(int j) const { return over_deflected_[j]; }
  int torque_bounded_joints() const { return torque_bounded_; }  // joints whose bound the torque lowered
  const Eigen::VectorXd& reference() const { return Gamma_ref_; }

  // J_S: ns x nv; J[k]: m_k x nv; gamma_ref[k]: m_k x m_k (symmetrised). Allocates
  // nothing in steady state (see null_space_hierarchy.hpp for the one exception).
  // torque: the joint torques tau* (na) the springs must carry, or null (no torque bound).
  ComplianceStatus solve(const Eigen::MatrixXd& support_jacobian, const std::vector<const Eigen::MatrixXd*>& J,
                         const std::vector<const Eigen::MatrixXd*>& gamma_ref,
                         const Eigen::VectorXd* torque = nullptr) noexcept;

  const Eigen::VectorXd& compliance() const { return Gamma_; }  // the last good Gamma
  const Eigen::MatrixXd& achieved(int k) const { return achieved_[static_cast<std::size_t>(k)]; }
  const Eigen::MatrixXd& lifted_jacobian(int k) const { return lifted_[static_cast<std::size_t>(k)]; }
  SupportKind support_kind() const { return lifting_.kind(); }
  ComplianceStatus status() const { return status_; }
  const NullSpaceHierarchy& hierarchy() const { return hierarchy_; }
  bool hyperstatic_converged() const { return lm_converged_; }
  // Of the last hyperstatic solve (LM's and Newton's together when cold).
  int hyperstatic_iterations() const { return hyperstatic_iterations_; }
  double hyperstatic_cost() const { return hyperstatic_cost_; }  // 1/2 ||r||^2 of the Gamma kept
  bool hyperstatic_warm_started() const { return warm_started_; }
  // Per task and axis: the achieved compliance against the reference, the error, and for
  // an axis missed, whether it was out of reach and which joints at their bounds limit it
  // (compliance_misses.hpp). Those of the last good solve.
  const ComplianceMisses& misses() const { return misses_; }
  // Joints left out of a level as too weak for it (weak_joint_threshold), summed over the
  // levels, in the last linear solve.
  int weak_joints_dropped() const { return weak_joints_dropped_; }

private:
  ComplianceStatus fail(ComplianceStatus s) noexcept { return status_ = s; }
  void build_levels(const std::vector<const Eigen::MatrixXd*>& gamma_ref) noexcept;
  bool solve_linear(Eigen::VectorXd& Gamma) noexcept;

  int nv_, na_, ns_;
  std::vector<TaskVech> tasks_;
  ComplianceSettings settings_;
  SupportLifting lifting_, single_support_;
  NullSpaceHierarchy hierarchy_;
  BoundedCascade cascade_;
  HyperstaticLm lm_;
  HyperstaticNewton newton_;
  ComplianceMisses misses_;
  Eigen::VectorXd lo_, hi_, Gamma_ref_, Gamma_, candidate_, second_, zeros_, infinite_, limit_offset_, limit_slope_, hi_solve_;
  Eigen::Array<bool, Eigen::Dynamic, 1> over_deflected_;
  int torque_bounded_ = 0;
  int weak_joints_dropped_ = 0;
  std::vector<Eigen::MatrixXd> lifted_, Cv_, achieved_, weighted_;
  std::vector<Eigen::VectorXd> v_;
  Eigen::MatrixXd single_support_jacobian_;
  ComplianceStatus status_ = ComplianceStatus::ok;
  bool lm_converged_ = true;
  bool warm_ = false;          // the last solve was hyperstatic and good: Gamma_ can start the next
  bool warm_started_ = false;
  int hyperstatic_iterations_ = 0;
  double hyperstatic_cost_ = 0;
  bool run_hyperstatic(const std::vector<const Eigen::MatrixXd*>& J, const Eigen::VectorXd& lo,
                       const Eigen::VectorXd& hi, Eigen::VectorXd& Gamma, HyperstaticMethod method,
                       int lm_iterations = -1, double lm_cost_tolerance = -1) noexcept;
  void solve_cold(const std::vector<const Eigen::MatrixXd*>& J, const Eigen::VectorXd& lo,
                  const Eigen::VectorXd& hi, bool started) noexcept;
  bool reference_is_default_ = true;  // Gamma_ref = mid-range of the bounds, until set
};

}  // namespace sotvsa::compliance
