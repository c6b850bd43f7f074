#include "vsa/math/vsa_mpc.hpp"

#include "vsa/math/maccepa_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace sotvsa::vsa {

namespace {
// How much more than the generic rule below the default weights charge for the stiffness
// motor's acceleration, per actuator, as measured on the paper's experiments. MACCEPA:
// 10 (its pretension loop at 1000 / 10^(1/4) = 560 rad/s). With the generic rule the
// MPC rides the pretension motor's acceleration barrier through every ramp, where the
// barrier's flat onset makes the Newton steps creep (2 to 7 iterations a tick), for no
// tracking gain: with 10 the README's A.1, A.2, A.3 and Fig. 8 metrics are the same to
// their digits (test_vsa_mpc DefaultWeights: pulse-train RMS 4.3812 vs 4.3813 N m, A.1
// with preview 0.1897 vs 0.1896), with 1.13 instead of 1.86 iterations per tick on A.1
// with preview. AwAS keeps 1: its lever is worth 2 % of the RMS error on the pulse train.
double stiffness_effort_scale(const ActuatorModel& model) {
  return dynamic_cast<const MaccepaModel*>(&model) != nullptr ? 10.0 : 1.0;
}
}  // namespace

VsaCostWeights default_weights(const ActuatorModel& model, double bandwidth) {
  VsaCostWeights w;
  const ActuatorLimits& l = model.limits();
  const double x2_nom = std::isfinite(l.x2_min + l.x2_max) ? 0.5 * (l.x2_min + l.x2_max) : 0.0;
  SpringMaps maps;
  model.evaluate(0.0, x2_nom, maps, MapOrder::kGradient);
  const double k0 = maps.stiffness;
  const double b4 = bandwidth * bandwidth * bandwidth * bandwidth;
  w.control[0] = w.torque * k0 * k0 / b4;
  // d tau / d x2 at a tenth of the deflection range: the x2 lever on the torque.
  const double x1_probe = std::isfinite(l.x1_max) ? 0.1 * l.x1_max : 0.0;
  model.evaluate(x1_probe, x2_nom, maps, MapOrder::kGradient);
  const double g2 = std::abs(maps.torque_gradient[1]);
  w.control[1] = g2 > 0 ? w.torque * g2 * g2 / b4 : w.control[0];
  w.control[1] *= stiffness_effort_scale(model);
  // Regularisation (see vsa_mpc.hpp). Each is sized against the torque term, in the
  // units of a torque error it is worth:
  // * a torque-rate error of K0 times 6 rad/s costs like a 1.9 N m error:
  //   damping of the torque error, which a 2.5 ms horizon cannot see the end of (without
  //   it MACCEPA overshoots 10 % on 10 N m pulses and more as the link speeds up). On
  //   the rate error, not on x1' itself, so that a previewed ramp is not slowed down;
  // * x2' at 0.1 m/s costs like a 0.03 N m error (1e-3 / rate^2): stops the
  //   coasting along the iso-torque curve;
  // * x2 a full range from nominal costs like a 2.5 N m error (6.4 / range^2): the weak
  //   pull that makes the free-stiffness equilibrium unique.
  // The rates these are sized against are fixed (6 rad/s, 0.1 m/s: the motor limits they
  // were sized and measured with, entities/vsa/README.md), not the model's limits: they
  // damp the loop, and a faster motor (AwAS's lever at 0.4 m/s since issue 16) must not
  // weaken that damping 16 times; the limits only bound.
  constexpr double kRateScale1 = 6.0, kRateScale2 = 0.1;  // [rad/s], [m/s]
  w.torque_rate = 3.6 / (k0 * k0 * kRateScale1 * kRateScale1);
  w.velocity[0] = 0.0;
  w.velocity[1] = 1e-3 / (kRateScale2 * kRateScale2);
  const double range = l.x2_max - l.x2_min;
  w.nominal_x2 = std::isfinite(range) ? 6.4 / (range * range) : 1.0;
  return w;
}

VsaMpc::VsaMpc(const ActuatorModel& model) : VsaMpc(model, [&] {
  VsaMpcSettings s;
  s.weights = default_weights(model);
  return s;
}()) {}

VsaMpc::VsaMpc(const ActuatorModel& model, const VsaMpcSettings& settings)
    : model_(&model), settings_(settings), problem_(model, settings.dt), solver_(problem_, settings.horizon) {
  configure(settings);
}

void VsaMpc::set_stiffness_weights(double running, double terminal) {
  settings_.weights.stiffness = running > 0 && std::isfinite(running) ? running : 0.0;
  settings_.weights.terminal_stiffness = terminal > 0 && std::isfinite(terminal) ? terminal : 0.0;
  problem_.set_weights(problem_weights(false));
}

VsaCostWeights VsaMpc::problem_weights(bool free_stiffness) const {
  VsaCostWeights w = settings_.weights;
  if (free_stiffness) {
    w.stiffness = w.terminal_stiffness = 0.0;
  }
  // The pull toward mid-range x2 makes the free-stiffness equilibrium unique; a tracked
  // stiffness does that itself, and the pull biases it (MACCEPA settled at 75 for a K* of
  // 60 N m/rad, AwAS at 188 for 115): off while K* is tracked. (It was kept as a crutch for
  // a knee asked too soft to carry the jump's impact; the compliance stage's torque bound
  // now keeps K* carriable, scripts/wholebody/jump.lua landing_torque.)
  if (!free_stiffness && (w.stiffness > 0 || w.terminal_stiffness > 0)) w.nominal_x2 = 0.0;
  return w;
}

void VsaMpc::configure(const VsaMpcSettings& s) {
  if (s.horizon < 1 || s.horizon > VsaProblem::max_horizon) {
    throw std::invalid_argument("VsaMpc: horizon " + std::to_string(s.horizon) + " outside [1, " +
                                std::to_string(VsaProblem::max_horizon) + "]");
  }
  if (!(s.dt > 0)) throw std::invalid_argument("VsaMpc: dt must be > 0");
  if (s.max_iterations < 1) throw std::invalid_argument("VsaMpc: max_iterations must be >= 1");
  if (s.max_passes < 0)
    throw std::invalid_argument("VsaMpc: max_passes must be >= 0 (0: no cap)");
  if (!(s.disturbance_observer_rate >= 0 && std::isfinite(s.disturbance_observer_rate)))
    throw std::invalid_argument("VsaMpc: disturbance_observer_rate must be finite and >= 0 [1/s] (0: no observer), not " +
                                std::to_string(s.disturbance_observer_rate));
  const VsaCostWeights& w = s.weights;
  if (!(w.torque >= 0 && w.terminal_torque >= 0 && w.stiffness >= 0 && w.terminal_stiffness >= 0 &&
        w.control.minCoeff() > 0 && w.velocity.minCoeff() >= 0 && w.torque_rate >= 0 && w.nominal_x2 >= 0 && w.barrier >= 0 &&
        w.barrier_margin > 0 && w.barrier_margin < 0.5 && w.accel_barrier_margin > 0 &&
        w.accel_barrier_margin < 0.5 && w.accel_barrier_curvature.minCoeff() >= 0 && w.accel_barrier_curvature.allFinite())) {
    throw std::invalid_argument(
        "VsaMpc: weights must be >= 0, control weights > 0, barrier margins in (0, 0.5), the acceleration "
        "barrier's curvature finite and >= 0");
  }
  settings_ = s;
  observer_gain_ = -std::expm1(-s.disturbance_observer_rate * s.dt);
  problem_.set_dt(s.dt);
  problem_.set_weights(s.weights);
  const ActuatorLimits& l = model_->limits();
  double nominal = s.nominal_x2;
  if (!std::isfinite(nominal)) nominal = std::isfinite(l.x2_min + l.x2_max) ? 0.5 * (l.x2_min + l.x2_max) : 0.0;
  problem_.set_nominal_x2(nominal);
  solver_.set_horizon(s.horizon);
  solver_.settings().max_iterations = s.max_iterations;
  solver_.settings().max_passes = s.max_passes;
  solver_.settings().expected_decrease_tolerance = s.expected_decrease_tolerance;
  solver_.settings().relative_tolerance = s.relative_tolerance;
  solver_.settings().step_tolerance = s.step_tolerance;
  solver_.settings().model_agreement_tolerance = s.model_agreement_tolerance;
  solver_.settings().linearise_at_shifted_trajectory = s.linearise_at_shifted_trajectory;
  set_control_scale();
  reset();
}

void VsaMpc::set_control_scale() {
  solver_.set_control_scale(Eigen::Vector2d(model_->limits().x1_accel_max, model_->limits().x2_accel_max));
  scale_revision_ = model_->revision();
}

void VsaMpc::reset() {
  solver_.set_controls(Eigen::Vector2d::Zero());
  warm_ = false;
  relaxation_ = {};
  stop_relaxation_ = {};
  safe_plan_length_ = 0;
  safe_plan_next_ = 0;
  disturbance_ = 0.0;
  output_ = VsaMpcOutput{};
}

void VsaMpc::seed(std::span<const Eigen::Vector2d> plan) {
  reset();
  const int n = std::min(static_cast<int>(plan.size()), settings_.horizon);
  for (int t = 0; t < n; ++t) solver_.set_control(t, plan[t]);
}

void VsaMpc::set_bounds_for(const VsaMpcInput& in) {
  const VsaBounds& nominal = problem_.nominal_bounds();
  VsaBounds b = nominal;
  // theta1' = x1' + q' must stay within the motor's rate limit.
  b.state_min[2] -= in.link_rate;
  b.state_max[2] -= in.link_rate;
  bool relaxed = false;
  const double fraction = settings_.weights.barrier_margin;
  // Where a coordinate is bound to go whatever the control: for a position, its
  // stopping point when braked now at `a`; for a rate, the rate itself.
  const auto reach = [&](int i, const Eigen::Vector2d& a, double& up, double& down) {
    up = down = in.state[i];
    if (i < 2 && a[i] > 0.0) {
      const double v = in.state[2 + i];
      if (v > 0) up += v * v / (2.0 * a[i]);
      if (v < 0) down -= v * v / (2.0 * a[i]);
    }
  };
  // A bound the reach has got to or past: every rollout would be infinite, so it moves
  // just beyond the reach for this solve (the barrier is then steep right there and
  // pushes back). `need` is how far past the bound the reach is (>= 0), `excess` how far
  // the bound moved at the last solve (0: it did not). The slack beyond the reach is
  // `tiny`, but while the reach stays at least tiny / 10 inside the last solve's bound
  // the bound does not move outward: a plan that spent the slack (the tracking cost pulls
  // into it) would otherwise be given it again at every tick, and the bound would ratchet
  // outward by up to `tiny` per tick (AggressiveReferences reproduces that: AwAS's x1 at
  // 1.41 times its limit). Closer than tiny / 10, or past the bound, it moves out just
  // enough to keep tiny / 10 of slack. As the state returns, the bound follows it back.
  const auto relax = [&](double need, double tiny, double& excess) {
    excess = excess > 0.0 ? std::max(need + 0.1 * tiny, std::min(excess, need + tiny)) : need + tiny;
    relaxed = true;
    return excess;
  };
  // The bounds [lo, hi] of one coordinate and its reach [down, up]: a bound the reach got
  // to moves beyond it; one it did not forgets its last move.
  const auto keep_outside = [&](double& lo, double& hi, double down, double up, double tiny, Relaxation& r) {
    if (down <= lo) {
      lo -= relax(lo - down, tiny, r.below);
    } else {
      r.below = 0.0;
    }
    if (up >= hi) {
      hi += relax(up - hi, tiny, r.above);
    } else {
      r.above = 0.0;
    }
  };
  // A link faster than motor 1's rate limit drives the deflection whatever the motor
  // does: x1' keeps the sign of -q' (its bounds exclude 0), so x1 cannot stop on that
  // side, and a braking barrier there would leave no feasible plan. That side has no
  // braking point for this solve (the state barrier, relaxed if need be, still holds x1).
  const bool x1_cannot_stop_down = b.state_max[2] <= 0.0, x1_cannot_stop_up = b.state_min[2] >= 0.0;
  for (int i = 0; i < 4; ++i) {
    const double range = nominal.state_max[i] - nominal.state_min[i];
    if (!std::isfinite(range)) continue;
    const double tiny = 0.05 * fraction * range;
    // State barrier: past (or at) a bound even when braking as hard as the fallback law.
    double up, down;
    reach(i, problem_.fallback_accel(), up, down);
    keep_outside(b.state_min[i], b.state_max[i], down, up, tiny, relaxation_[i]);
    // Terminal braking barrier: the same at its own (gentler) deceleration.
    if (i < 2) {
      reach(i, problem_.braking_accel(), up, down);
      keep_outside(b.stop_min[i], b.stop_max[i], down, up, tiny, stop_relaxation_[i]);
      if (i == 0 && x1_cannot_stop_down) b.stop_min[0] = -std::numeric_limits<double>::infinity();
      if (i == 0 && x1_cannot_stop_up) b.stop_max[0] = std::numeric_limits<double>::infinity();
    }
  }
  problem_.set_bounds(b);
  output_.bounds_relaxed = relaxed;
}

bool VsaMpc::prepare(const VsaMpcInput& in) {
  const bool inputs_finite = in.state.allFinite() && std::isfinite(in.torque_ref) && std::isfinite(in.torque_ref_rate) &&
                             std::isfinite(in.link_rate) && std::isfinite(in.link_accel);
  if (!inputs_finite) {
    output_.reason = MpcFault::kNonFiniteInput;
    apply_safe_command(in.state, in.state.allFinite(), std::isfinite(in.link_accel) ? in.link_accel : 0.0);
    return false;
  }
  const bool free_stiffness = !std::isfinite(in.stiffness_ref);
  // The problem's weights are the settings' but for the stiffness pair, which follows
  // the input: set them only when that changes (set_weights recomputes the margins).
  const VsaCostWeights w = problem_weights(free_stiffness);
  if (problem_.weights().stiffness != w.stiffness || problem_.weights().terminal_stiffness != w.terminal_stiffness ||
      problem_.weights().nominal_x2 != w.nominal_x2) {
    problem_.set_weights(w);
  }
  update_disturbance(in);
  const double stiffness_rate = (free_stiffness || !std::isfinite(in.stiffness_ref_rate)) ? 0.0 : in.stiffness_ref_rate;
  problem_.set_reference(in.torque_ref - disturbance_, free_stiffness ? 0.0 : in.stiffness_ref, in.torque_ref_rate,
                         settings_.horizon, stiffness_rate);
  // The step tolerance is relative to the acceleration limits, which a parameter change
  // between ticks may have moved (as it moves the barriers: set_bounds_for).
  if (model_->revision() != scale_revision_) set_control_scale();
  set_bounds_for(in);
  return true;
}

void VsaMpc::update_disturbance(const VsaMpcInput& in) {
  if (observer_gain_ > 0.0 && std::isfinite(in.measured_torque)) {
    const double innovation = in.measured_torque - model_->torque(in.state[0], in.state[1]);
    if (std::isfinite(innovation)) disturbance_ += observer_gain_ * (innovation - disturbance_);
  }
  output_.disturbance_estimate = disturbance_;
}

bool VsaMpc::finish(const VsaMpcInput& in, const DdpStatistics& stats, const Eigen::Vector2d* plan,
                    double predicted_torque, double predicted_stiffness) {
  output_.stats = stats;
  if (plan == nullptr || !stats.usable() || !plan[0].allFinite()) {
    output_.reason = MpcFault::kSolverFailed;
    warm_ = false;
    apply_safe_command(in.state, true, in.link_accel);
    return false;
  }
  warm_ = true;
  const Eigen::Vector2d& u0 = plan[0];
  output_.control = u0;
  output_.motor_accel = Eigen::Vector2d(u0[0] + in.link_accel, u0[1]);
  output_.predicted_torque = predicted_torque;
  output_.predicted_stiffness = predicted_stiffness;
  output_.fault = false;
  output_.reason = MpcFault::kNone;
  output_.consecutive_faults = 0;
  // Keep the rest of this plan as the fallback for the next ticks.
  safe_plan_length_ = settings_.horizon;
  for (int t = 0; t < safe_plan_length_; ++t) safe_plan_[t] = plan[t];
  safe_plan_next_ = 1;
  return true;
}

const VsaMpcOutput& VsaMpc::step(const VsaMpcInput& in) {
  if (!prepare(in)) return output_;
  if (warm_) solver_.shift();
  const DdpStatistics& stats = solver_.solve(in.state);
  const bool ok = finish(in, stats, &solver_.control(0), solver_.knot_data(1).maps.torque,
                         solver_.knot_data(1).maps.stiffness);
  if (!ok) solver_.set_controls(Eigen::Vector2d::Zero());
  return output_;
}

void VsaMpc::apply_safe_command(const Eigen::Vector4d& state, bool state_known, double link_accel) {
  output_.fault = true;
  ++output_.consecutive_faults;
  Eigen::Vector2d u = Eigen::Vector2d::Zero();
  if (safe_plan_next_ < safe_plan_length_) {
    u = safe_plan_[safe_plan_next_++];
  } else if (state_known) {
    // Brake both motors to rest at a quarter of their acceleration limits.
    const ActuatorLimits& l = model_->limits();
    const Eigen::Vector2d a_max(0.25 * l.x1_accel_max, 0.25 * l.x2_accel_max);
    for (int i = 0; i < 2; ++i) {
      u[i] = std::clamp(-state[2 + i] / settings_.dt, -a_max[i], a_max[i]);
    }
  }
  output_.control = u;
  output_.motor_accel = Eigen::Vector2d(u[0] + link_accel, u[1]);
}

std::string describe_fault(const VsaMpcOutput& o) {
  if (!o.fault) return "";
  const std::string held = " (" + std::to_string(o.consecutive_faults) +
                           " tick(s) in a row; a safe command is applied: the rest of the last plan, or braking)";
  switch (o.reason) {
    case MpcFault::kNonFiniteInput:
      return "a non-finite input: the measured spring state, tau_ref or the link terms" + held;
    case MpcFault::kSolverFailed: {
      const char* why = o.stats.status == DdpStatus::kInfeasibleStart ? "every start crossed a limit (infeasible)"
                        : o.stats.status == DdpStatus::kNonFinite     ? "a non-finite value appeared in the solve"
                                                                      : "no usable trajectory";
      return std::string("the DDP solve failed: ") + why + held;
    }
    case MpcFault::kNone: break;
  }
  return "a fault" + held;
}

}  // namespace sotvsa::vsa
