// The joint-stage optimal-control problem of one VSA (paper §IV-B/C), in the form the
// DdpSolver expects. Its per-knot terms are vsa_knot.hpp's (the lockstep kernel runs the
// same code on lanes); this class holds the configuration and evaluates the model.
//
// One idea: with x = (x1, x2, x1', x2') and u = (x1'', x2'') the prediction model is an
// exact double integrator, x+ = A x + B u with constant A, B; every nonlinearity of the
// actuator sits in the cost, through tau(x1, x2) and K(x1, x2). So fx, fu are computed
// once, and each knot costs one model evaluation, whose values and gradients are cached
// in KnotData by the rollout and reused by the derivatives (no second evaluation).
//
// Running cost (terminal: the same state terms with terminal weights, no control):
//   w_tau (tau - tau*)^2 + w_K (K - K*)^2                       tracking (w_K = 0: free)
//   + q1 u1^2 + q2 u2^2                                         control effort
//   + w_r (grad tau . (x1', x2') - dtau*/dt)^2                  torque-rate error (damping)
//   + v1 x1'^2 + v2 x2'^2 + n (x2 - x2_nominal)^2               regularisation (see mpc)
//   + w_b sum_i b(x_i; limits) + w_b sum_j b(u_j; accel limits) barrier (barrier.hpp)
//   + w_b sum_i b(stop_i; limits)                               braking barrier (below)
//   + w_b sum_j s(u_j; accel limits)                            its smooth part (ditto)
// Braking barrier (every knot): the barrier of the point where x1 (and x2) would stop if
// braked from the knot's state at the acceleration limit less the acceleration barrier's
// margin (1200 rad/s^2 for motor 1 by default). The horizon (2.5 ms) is shorter than the
// motor's stopping time at full speed (13 rad/s / 1200 rad/s^2 = 11 ms): without it, a
// plan can end at full speed just inside a limit that it can no longer avoid; at the
// terminal knot only, a plan could brake harder than 1200 inside its horizon and postpone
// the braking tick after tick (x1 at 1.40 times its limit at 13 rad/s).
// Hessians are Gauss-Newton by default (2 w grad tau grad tau^T, always PSD); the full
// Newton Hessian (adding the residual times the model's second derivatives) is an option.
// The torque-rate residual's Jacobian keeps only its velocity part (grad tau); the
// neglected d(grad tau)/dx . x' is second order in the deflection rate.
#pragma once

#include "vsa/math/actuator_model.hpp"
#include "ocp/ddp_solver.hpp"
#include "vsa/math/vsa_knot.hpp"

#include <Eigen/Core>

#include <cstdint>

namespace sotvsa::vsa {

using ocp::CostDerivatives;
using ocp::DdpSettings;
using ocp::DdpSolver;
using ocp::DdpStatistics;
using ocp::DdpStatus;

struct VsaCostWeights {
  double torque = 1.0;               // w_tau [1/(N m)^2]
  double terminal_torque = 10.0;     // w_T
  double stiffness = 0.0;            // w_K [1/(N m/rad)^2]; 0 = free stiffness
  double terminal_stiffness = 0.0;
  Eigen::Vector2d control{1e-7, 1e-5};     // q1 [1/(rad/s^2)^2], q2 [1/(m/s^2)^2]
  Eigen::Vector2d velocity{0.0, 0.0};      // v1 [1/(rad/s)^2], v2 [1/(m/s)^2]
  double torque_rate = 0.0;          // w_r [1/(N m/s)^2] on (dtau/dt - dtau*/dt)^2
  double nominal_x2 = 0.0;           // n [1/m^2], pull toward x2_nominal
  double barrier = 1.0;              // w_b
  double barrier_margin = 0.05;      // eps as a fraction of each range (limits) ...
  double accel_barrier_margin = 0.2; // ... and of each acceleration range
  // c of each acceleration barrier's smooth part (barrier.hpp, smooth_barrier_part), in
  // barrier units: keeps the barrier's curvature nonzero where the C^2 barrier is flat,
  // so that Newton does not creep at its onset. 0: the C^2 barrier alone. On the
  // stiffness motor only by default: there the C^2 barrier's curvature scale 1/eps^2 is
  // 80-800 times the effort weight's (AwAS 780, MACCEPA 78), on motor 1 8 times, and a
  // smooth part on motor 1 changed no iteration count (entities/vsa/README.md).
  Eigen::Vector2d accel_barrier_curvature{0.0, 0.003};
  bool gauss_newton = true;          // false: full Newton Hessian of the tracking terms
};

// The barrier's margins eps (from the model's ranges) and the zones where it is exactly
// 0, [min + eps, max - eps] of the current bounds: inside (the common case) a knot skips
// the barrier entirely.
struct BarrierMargins {
  Eigen::Vector4d state_eps, state_free_min, state_free_max;
  Eigen::Vector2d control_eps, control_free_min, control_free_max;
  // Centre and inverse half width of each control's range in the model, for the smooth
  // part of its barrier (inv_half = 0 where a limit is infinite: no smooth part).
  Eigen::Vector2d control_mid, control_inv_half;
  Eigen::Vector2d control_smooth;  // c of each control's smooth part (0: none)
};

// Box bounds of x and u used by the barrier for one solve (the MPC may move them).
struct VsaBounds {
  Eigen::Vector4d state_min, state_max;
  Eigen::Vector2d control_min, control_max;
  // Bounds of the terminal braking barrier's stopping points of (x1, x2): the position
  // limits, unless the measured state cannot honour even those (see VsaMpc).
  Eigen::Vector2d stop_min, stop_max;
};

class VsaProblem {
 public:
  static constexpr int nx = 4;
  static constexpr int nu = 2;
  static constexpr int max_horizon = 32;
  static constexpr bool constant_dynamics = true;
  static constexpr bool double_integrator = true;  // lets DdpSolver use block formulas

  using State = Eigen::Matrix<double, nx, 1>;
  using Control = Eigen::Matrix<double, nu, 1>;
  using StateMatrix = Eigen::Matrix<double, nx, nx>;
  using InputMatrix = Eigen::Matrix<double, nx, nu>;

  struct KnotData {
    SpringMaps maps;
  };

  VsaProblem(const ActuatorModel& model, double dt);

  // Configuration (may be called between solves; allocates nothing).
  void set_dt(double dt) {
    dt_ = dt;
    knot_.tau_rate = torque_ref_rate();
  }
  double dt() const { return dt_; }
  void set_weights(const VsaCostWeights& w);
  const VsaCostWeights& weights() const { return weights_; }
  // Bounds from the model's limits (the default).
  VsaBounds bounds_from_model() const;
  // The same, cached until the model's parameters change (ActuatorModel::revision):
  // what the barrier margins are sized from.
  const VsaBounds& nominal_bounds() {
    if (model_->revision() != nominal_revision_) refresh_nominal();
    return nominal_;
  }
  void set_bounds(const VsaBounds& bounds);
  const VsaBounds& bounds() const { return bounds_; }
  const ActuatorModel& model() const { return *model_; }

  // References over the horizon: tau*_t = torque + torque_rate * t * dt (the paper:
  // tau_t* = tau_T*, i.e. rate 0; a known rate removes the lag of a ramp), and the same
  // for K*_t with stiffness_rate (a stiffness reference previewed like the torque's).
  // `horizon` is the index of the terminal knot.
  void set_reference(double torque, double stiffness, double torque_rate = 0.0, int horizon = 0,
                     double stiffness_rate = 0.0) {
    torque_ref_ = torque;
    stiffness_ref_ = stiffness;
    torque_ref_step_ = torque_rate * dt_;
    stiffness_ref_step_ = stiffness_rate * dt_;
    terminal_index_ = horizon;
    knot_.tau_ref = torque_ref_;
    knot_.tau_step = torque_ref_step_;
    knot_.tau_rate = torque_ref_rate();
    knot_.k_ref = stiffness_ref_;
    knot_.k_step = stiffness_ref_step_;
  }
  void set_nominal_x2(double x2) { nominal_x2_ = knot_.x2nom = x2; }
  // The deceleration the braking barrier assumes for x1, x2 [rad/s^2, m/s^2].
  const Eigen::Vector2d& braking_accel() const { return braking_accel_; }
  double nominal_x2() const { return nominal_x2_; }
  const BarrierMargins& margins() const { return margins_; }
  // The references of the current solve (set_reference).
  double torque_ref(int t) const { return torque_ref_ + torque_ref_step_ * t; }
  double torque_ref_rate() const { return torque_ref_step_ / dt_; }
  double torque_ref_step() const { return torque_ref_step_; }  // per sample
  double stiffness_ref(int t) const { return stiffness_ref_ + stiffness_ref_step_ * t; }
  double stiffness_ref() const { return stiffness_ref_; }
  double stiffness_ref_step() const { return stiffness_ref_step_; }  // per sample
  int terminal_index() const { return terminal_index_; }

  // DdpSolver interface.
  State dynamics(int, const State& x, const Control& u) const {
    State next;
    knot::dynamics(dt_, 0.5 * dt_ * dt_, x.data(), u.data(), next.data());
    return next;
  }
  void dynamics_derivatives(int, const State&, const Control&, StateMatrix& fx, InputMatrix& fu) const;
  // The guess that is feasible whenever the MPC's bound relaxation made the measured
  // state's reach admissible.
  // Braking both rates to zero at fallback_accel() (95 % of the limits: the hardest the
  // acceleration barrier allows).
  Control fallback_control(int, const State& x) const {
    Control u;
    knot::fallback_control(knot_, dt_, x.data(), u.data());
    return u;
  }
  const Eigen::Vector2d& fallback_accel() const { return fallback_accel_; }
  double running_cost(int t, const State& x, const Control& u, KnotData& d) const;
  void running_cost_derivatives(int t, const State& x, const Control& u, const KnotData& d,
                                CostDerivatives<nx, nu>& out) const;
  double terminal_cost(const State& x, KnotData& d) const;
  void terminal_cost_derivatives(const State& x, const KnotData& d, CostDerivatives<nx, nu>& out) const;
  // The same costs from knot data that already hold the model at x (a shifted plan):
  // no model evaluation. +inf past a bound.
  double running_cost_from_data(int t, const State& x, const Control& u, const KnotData& d) const;
  double terminal_cost_from_data(const State& x, const KnotData& d) const;

 private:
  // The margins, braking and fallback accelerations from the model's ranges; then the
  // free zones of the current bounds.
  void refresh_nominal();
  void update_margins();
  // knot_ from the weights, bounds and margins (the references are set as they change);
  // per tick, only the bounds and the free zones change.
  void update_knot();
  void update_knot_bounds();

  const ActuatorModel* model_;
  double dt_;
  VsaCostWeights weights_;
  VsaBounds bounds_;
  BarrierMargins margins_;
  VsaBounds nominal_;
  std::uint64_t nominal_revision_ = 0;  // model revision nominal_ was computed at
  Eigen::Vector2d braking_accel_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d fallback_accel_ = Eigen::Vector2d::Zero();
  double torque_ref_ = 0.0;
  double stiffness_ref_ = 0.0;
  double stiffness_ref_step_ = 0.0;
  double torque_ref_step_ = 0.0;
  int terminal_index_ = 0;
  double nominal_x2_ = 0.0;
  MapOrder rollout_order_ = MapOrder::kGradient;
  // What the per-knot functions (vsa_knot.hpp) read: the above as one solve sees them.
  knot::KnotParams<double> knot_{};
};

using VsaDdpSolver = DdpSolver<VsaProblem>;

}  // namespace sotvsa::vsa

// The 4 x 2 instantiation is compiled once, in vsa_problem.cpp.
extern template class sotvsa::ocp::DdpSolver<sotvsa::vsa::VsaProblem>;
