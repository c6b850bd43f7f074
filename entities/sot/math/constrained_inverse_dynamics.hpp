// Constrained whole-body inverse dynamics: the task hierarchy of WholeBodyInverseDynamics
// on the hierarchical QP (hierarchical_qp.hpp), with the contact wrenches as unknowns so
// that friction, centre-of-pressure and torque limits can bound them (docs/hqp.md sec. 6).
//
// The one idea (as in TSID): unknowns x = (qdd, w), w one 6-D wrench per sole (ON the
// robot, at the sole frame's origin, world axes, linear first: the rows of a
// world-aligned sole Jacobian). The torque is the joint rows of the dynamics,
// tau = A_a qdd + b_a - J_a' w, so it is not an unknown. Levels, in priority order:
//   0 hard  the base rows of the dynamics  A_u qdd + b_u = J_u' w  (nv - na) and the rigid
//           soles  J_s qdd + a_s = 0  (6 per sole; a released sole: w_s = 0 instead)
//   1 hard  one wrench cone per sole (17 rows, wrench_cone()) and the torque limits
//           tau_lower <= tau <= tau_upper (na rows)
//   2       the torque rate: |tau - tau_prev| <= torque_step (na rows; tau_prev the last good
//           solve's torque; +inf: off). Below the hard levels, so the cones never yield to
//           it (where they force a bigger step it is the least one); above every task, so
//           no task makes the torque step when a bound activates: the tasks take what is
//           left. By default (RateTrigger::on_change) it binds only from a solve whose
//           active set changed (or a sole was released) until the exact optimum is one
//           step away again; elsewhere the torque is the exact optimum (docs/hqp.md 6.14).
//   2..     the tasks, one level each: lower <= J qdd + drift <= upper (an equality when
//           lower == upper, i.e. a desired acceleration)
//   last    the regularisation: tau = 0 (default; after the tasks it chooses the internal
//           forces of a double support, and gives the torque today's equality-only solver
//           gives) or w = 0.
// When level 1 cannot hold (a push that no wrench inside the cones rejects), the solve
// returns the least-violating torque with the dynamics and the soles still exact, and
// status() says infeasible; it never holds an old torque for that.
//
// Usage (sizes fixed once; the tick allocates nothing and throws nothing):
//   ConstrainedInverseDynamics id(nv, na, 2, {3, 3, na});     // two soles; CoM, chest, posture
//   id.sole(0).J = J_r_sole; id.sole(0).drift = ...; id.sole(0).geometry.friction = 0.5;
//   id.task(0).J = Jcom; id.task(0).drift = ...; id.task(0).set_reference(ddc_ref);
//   id.torque_upper() = tau_max; id.torque_lower() = -tau_max;
//   if (id.solve(M, b)) send(id.tau());  // id.status(): optimal or infeasible (least-violating)
#pragma once

#include "sot/math/hierarchical_qp.hpp"
#include "sot/math/hqp_warm_start.hpp"

#include <Eigen/Core>

#include <limits>
#include <vector>

namespace sotvsa::sot {

// Where the cone keeps a sole's centre of pressure (p_x, p_y), about the rectangle's centre:
//   rectangle  |p_x| <= X, |p_y| <= Y: right for a rigid contact with unilateral corners
//   diamond    |p_x| / X + |p_y| / Y <= 1: every corner of a rigid foot on 4 equal corner
//              springs stays down (its corner forces are f_z/4 (1 +- p_x/X +- p_y/Y), the
//              simulator's feet; docs/hqp.md sec. 6.13). Inside the rectangle, so it
//              replaces the rectangle's 4 rows (the cone keeps 17 rows).
enum class CopRegion { rectangle, diamond };

// A rectangular sole in its frame's xy plane (z: the ground normal, out of the ground).
struct SoleGeometry {
  double length = 0.23;      // along x [m] (HRP-2's sole, scripts/models/hrp2_vsa.urdf)
  double width = 0.136;      // along y [m]
  double center_x = 0.015;   // the rectangle's centre in the sole frame [m]
  double center_y = 0.0;
  double friction = 0.3;     // mu of the pyramid |f_x|, |f_y| <= mu f_z at every corner
  double min_normal_force = 0.0;  // f_z >= this [N]
  // f_z <= this [N] (+inf: no bound). Ramped to 0 before a release, the sole then carries
  // nothing (every row of the cone holds only w_c = 0) and letting it go changes no force
  // (the take-off of scripts/wholebody/jump.lua, docs/hqp.md sec. 6.11). Below
  // min_normal_force it wins: f_min is taken as min(f_min, f_max).
  double max_normal_force = std::numeric_limits<double>::infinity();
  CopRegion cop_region = CopRegion::rectangle;
  // diamond only: each corner force of the 4-spring foot >= this [N] (0: the diamond itself;
  // > 0 a diamond that shrinks as the sole unloads, |p_x|/X + |p_y|/Y <= 1 - 4 f_c / f_z).
  // Capped at max_normal_force / 4, so that a sole ramped to 0 still has a feasible cone.
  double min_corner_force = 0.0;
};

// The linearised contact wrench cone of a rectangular sole (Caron, Pham, Nakamura, ICRA
// 2015, "Stability of surface contacts for humanoid robots"): the wrenches that 4 corner
// forces, each in its friction pyramid, can make. Rows U, U w_c >= (f_min, 0, ..., 0), on
// w_c = (f, n) at the rectangle's centre in the sole's axes (X, Y its half length, width):
//   0      f_min <= f_z (<= f_max)                             unilateral (and the upper bound)
//   1-4    mu f_z -+ f_x >= 0, mu f_z -+ f_y >= 0              friction
//   5-8    Y f_z -+ n_x >= 0, X f_z -+ n_y >= 0                centre of pressure (rectangle)
//          or (f_z +- n_x / Y -+ n_y / X) / 4 >= f_c            (diamond: the corner forces
//                                                               of a rigid foot on 4 springs)
//   9-16   mu (X + Y) f_z -+ (Y f_x +- mu n_x) -+ (X f_y +- mu n_y) -+ n_z >= 0   yaw
// (docs/hqp.md sec. 6.2, 6.13).
constexpr int kWrenchConeRows = 17;
using WrenchCone = Eigen::Matrix<double, kWrenchConeRows, 6>;
void wrench_cone(const SoleGeometry& g, WrenchCone& U);
// What row r of the cone bounds ("unilateral", "friction_x-", "cop_y+", "yaw_max", ...;
// the diamond's rows: "corner_front_left", ...).
const char* wrench_cone_row_name(int r, CopRegion region = CopRegion::rectangle);
// The lower bound of rows 5-8: min(min_corner_force, max_normal_force / 4) for the
// diamond (>= 0), 0 for the rectangle.
double corner_force_floor(const SoleGeometry& g);
// The map from the wrench at the sole frame's origin in world axes to w_c: R (3 x 3) is the
// sole's orientation in the world.
void sole_wrench_map(const SoleGeometry& g, const Eigen::Matrix3d& R, Eigen::Matrix<double, 6, 6>& T);

struct ConstrainedSole {
  Eigen::MatrixXd J;      // 6 x nv: the sole frame, world-aligned, linear first
  Eigen::VectorXd drift;  // 6: Jdot v
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // the sole's orientation (world)
  SoleGeometry geometry;
  bool active = true;     // false: released (w = 0, the sole's rows free)
};

// lower <= J qdd + drift <= upper; lower == upper: a desired acceleration.
struct BoundedTask {
  Eigen::MatrixXd J;      // m x nv
  Eigen::VectorXd drift;  // m
  Eigen::VectorXd lower, upper;  // m; -inf / +inf: one-sided
  bool active = true;     // false: the level constrains nothing
  void set_reference(const Eigen::Ref<const Eigen::VectorXd>& ddx_ref) {
    lower = ddx_ref;
    upper = ddx_ref;
  }
};

// The last level: tau = 0, w = 0, or tau = 0 with each active sole's moments at its
// rectangle's centre (sole axes) weighted by moment_weight() (= 0: its CoP at the centre,
// no yaw moment). The weighted rows make the wrenches unique where tau = 0 leaves a sole's
// moment loosely determined, so the active set has no free direction to jump along
// (docs/hqp.md sec. 6.13).
enum class Regularisation { torque, wrench, torque_and_moments };

// When the torque-rate level binds: on_change, from a solve whose exact optimum's active set
// changed (or where a sole was released; not where a sole lands or a task is switched:
// the impact needs its torque at once) until the exact optimum is within one step
// (then the exact optimum; a second solve in those ticks); always, at every solve (one
// solve: fast references are rate-limited too, which measured worse: docs/hqp.md sec. 6.14).
enum class RateTrigger { on_change, always };

class ConstrainedInverseDynamics {
public:
  // nv velocities, na actuated (the last na; nv - na base rows), `soles` 6-D soles,
  // task_rows per task in priority order. Throws std::invalid_argument naming a bad size.
  ConstrainedInverseDynamics(int nv, int na, int soles, const std::vector<int>& task_rows,
                             Regularisation regularisation = Regularisation::torque, HqpSettings settings = {});

  int nv() const { return nv_; }
  int na() const { return na_; }
  int soles() const { return static_cast<int>(soles_.size()); }
  int tasks() const { return static_cast<int>(tasks_.size()); }
  ConstrainedSole& sole(int s) { return soles_[static_cast<std::size_t>(s)]; }
  const ConstrainedSole& sole(int s) const { return soles_[static_cast<std::size_t>(s)]; }
  BoundedTask& task(int i) { return tasks_[static_cast<std::size_t>(i)]; }
  const BoundedTask& task(int i) const { return tasks_[static_cast<std::size_t>(i)]; }
  Eigen::VectorXd& torque_lower() { return tau_lower_; }  // na, default -inf
  Eigen::VectorXd& torque_upper() { return tau_upper_; }  // na, default +inf
  const Eigen::VectorXd& torque_lower() const { return tau_lower_; }
  const Eigen::VectorXd& torque_upper() const { return tau_upper_; }
  // The torque-rate level: joint j's torque moves at most torque_step()[j] [N m] from the last
  // good solve's (na, default +inf: off, the exact lexicographic optimum). Read at every
  // solve; the first solve (and the one after forget_previous_torque()) has no bound.
  Eigen::VectorXd& torque_step() { return tau_step_; }
  const Eigen::VectorXd& torque_step() const { return tau_step_; }
  void forget_previous_torque() { have_previous_tau_ = false; rate_engaged_ = false; }
  RateTrigger& rate_trigger() { return rate_trigger_; }
  // on_change: each joint's bound also kept between its last torque and the exact optimum's
  // (default true; false: only |tau - tau_prev| <= step).
  bool& rate_toward_exact() { return toward_exact_; }
  // on_change: whether the last solve was the rate-bounded one, and the exact optimum's
  // torque it was made from (valid when it was).
  bool rate_engaged() const { return rate_engaged_; }
  // The active-set steps of the last tick's first solve (the exact one under on_change; the
  // tick's only one unless rate_engaged(): then the second's are workspace().iterations).
  int first_solve_iterations() const { return first_solve_iterations_; }
  const Eigen::VectorXd& exact_tau() const { return exact_tau_; }
  // torque_and_moments: the weight of the soles' moments against the torques (N m per N m;
  // read at every solve, >= 0).
  double& moment_weight() { return moment_weight_; }
  Regularisation regularisation() const { return regularisation_; }

  // One tick: M (A, nv x nv) and b (nv). Returns true with a torque (status() optimal, or
  // infeasible / iteration_limit: the least-violating one); false, keeping the last good
  // tau, qdd and w, for an invalid input (wrong sizes, non-finite, crossed bounds) or a
  // numerical failure.
  bool solve(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b);

  HqpStatus status() const { return ws_.status; }
  // The level the status is about (-1: none); what it holds:
  enum class LevelKind { none, dynamics, bounds, torque_rate, task, regularisation };
  LevelKind failed_level_kind() const;
  int failed_task() const;  // the task index when failed_level_kind() is task, else -1

  const Eigen::VectorXd& tau() const { return tau_; }
  const Eigen::VectorXd& qdd() const { return qdd_; }
  const Eigen::VectorXd& wrench() const { return w_; }  // 6 per sole, stacked
  // Task i under the last good solve: J qdd + drift, and its distance to [lower, upper].
  const Eigen::VectorXd& task_acceleration(int i) const { return held_ddx_[static_cast<std::size_t>(i)]; }
  double residual_norm(int i) const { return held_residual_[static_cast<std::size_t>(i)]; }

  // The active set of the last solve: row r of sole s's cone is at its bound; joint j's
  // torque is at its lower (-1) or upper (+1) limit (0: inside); row r of task i is at its
  // lower (-1) or upper (+1) bound (equalities: 0).
  bool cone_active(int s, int r) const;
  int torque_at_limit(int j) const;
  int task_bound_active(int i, int r) const;
  // Joint j's torque at the torque-rate level's bound in the last solve: at tau_prev -
  // torque_step (-1), + torque_step (+1), 0 inside (or no bound). torque_rate_violation():
  // how far (N m, 2-norm over the joints) the hard levels forced the torque beyond it (0
  // where the level holds).
  int torque_rate_binding(int j) const;
  double torque_rate_violation() const;
  // Whether the last exact solve's active set (every level's rows at a bound) differs from
  // the one before it (false for the first solve): the ticks where the exact optimum may jump.
  bool active_set_changed() const { return active_set_changed_; }

  const HqpProblem& problem() const { return problem_; }
  const HqpWorkspace& workspace() const { return ws_; }
  HqpWorkspace& workspace() { return ws_; }

private:
  static std::vector<int> level_rows(int nv, int na, int soles, const std::vector<int>& task_rows);
  void fill(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b);
  void set_cold_start(const Eigen::Ref<const Eigen::MatrixXd>& A);
  void set_rate_bounds(bool bounded, const Eigen::Ref<const Eigen::VectorXd>& b, const Eigen::VectorXd* toward = nullptr);
  bool torque_of_solution(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b);
  void sole_switches(bool& released, bool& landed);
  bool finite_inputs(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& b) const;

  int nv_, na_, nw_;
  int dynamics_level_;  // -1 for a fixed base without soles
  int bounds_level_, rate_level_, first_task_level_, regularisation_level_;
  Regularisation regularisation_;
  std::vector<ConstrainedSole> soles_;
  std::vector<BoundedTask> tasks_;
  Eigen::VectorXd tau_lower_, tau_upper_, tau_step_;
  bool have_previous_tau_ = false, rate_bounded_ = false;
  Eigen::VectorXd tau_prev_;  // the torque the last solve's rate level was about
  Eigen::VectorXd exact_tau_;
  RateTrigger rate_trigger_ = RateTrigger::on_change;
  bool rate_engaged_ = false;
  bool toward_exact_ = true;
  std::vector<char> previous_active_;  // the soles' active flags at the last solve
  std::vector<HqpRowState> previous_active_set_;
  bool active_set_changed_ = false;
  HqpProblem problem_;
  HqpWorkspace ws_;
  // The exact and the rate-bounded solves share ws_, but each starts from its own last
  // solve (docs/hqp.md sec. 6.17): the warm start of the one ws_ does not hold is kept
  // here; ws_holds_rate_: ws_ holds the rate-bounded one's.
  HqpWarmStart exact_warm_, rate_warm_;
  bool ws_holds_rate_ = false;
  int first_solve_iterations_ = 0;
  Eigen::VectorXd tau_, qdd_, w_, tau_try_;
  std::vector<Eigen::VectorXd> held_ddx_;
  std::vector<double> held_residual_;
  WrenchCone U_;
  Eigen::Matrix<double, 6, 6> T_;
  double moment_weight_ = 0.1;
  bool invalid_sizes_ = false;
};

}  // namespace sotvsa::sot
