// A fixed-size Differential Dynamic Programming solver (paper §III-B).
//
// One idea: DDP is Newton's method on the control sequence, organised in time. Around
// the current trajectory (xs, us) the backward pass builds, knot by knot from the end, a
// quadratic model of the cost-to-go V(x) and the local LQR law du = k + K dx; the
// forward pass rolls the law out with a step alpha and keeps it only if the true cost
// falls enough (Armijo) and stays finite (a rollout that crosses a barrier costs +inf and
// is rejected). Levenberg-Marquardt regularisation mu I on Quu is the fallback when Quu is
// not positive definite or the line search fails; it shrinks again after good steps.
//
// The solver knows the problem only through the concept DdpProblem (ddp_problem.hpp: a
// small static interface, models separate from solvers as in Crocoddyl, but by template).
// Everything is fixed-size and stored in the solver: solve() allocates nothing and
// throws nothing.
//
//   ocp::DdpSolver<Problem> solver(problem, horizon);
//   solver.set_controls(u0);                 // the initial guess
//   const DdpStatistics& s = solver.solve(x0);   // then state(t), control(t), gains
//   solver.shift();                          // an MPC's warm start for the next tick
#pragma once

#include "ocp/ddp_problem.hpp"
#include "ocp/ddp_settings.hpp"
#include "ocp/double_integrator_pass.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

namespace sotvsa::ocp {

template <DdpProblem Problem>
class DdpSolver {
 public:
  static constexpr int nx = Problem::nx;
  static constexpr int nu = Problem::nu;
  static constexpr int max_horizon = Problem::max_horizon;
  static constexpr int kMaxRecordedCosts = 256;

  using State = Eigen::Matrix<double, nx, 1>;
  using Control = Eigen::Matrix<double, nu, 1>;
  using StateMatrix = Eigen::Matrix<double, nx, nx>;
  using InputMatrix = Eigen::Matrix<double, nx, nu>;
  using Gain = Eigen::Matrix<double, nu, nx>;
  using KnotData = typename Problem::KnotData;
  using Derivatives = CostDerivatives<nx, nu>;

  explicit DdpSolver(const Problem& problem, int horizon = max_horizon)
      : problem_(&problem) {
    set_horizon(horizon);
    for (auto& traj : trajectories_) for (auto& u : traj.us) u.setZero();
    for (auto& k : k_) k.setZero();
    for (auto& K : K_) K.setZero();
  }

  // Typical magnitude of each control, for step_tolerance (e.g. the actuator limits).
  void set_control_scale(const Control& scale) { inverse_control_scale_ = scale.cwiseInverse(); }

  // Horizon T (number of controls), 1 <= T <= max_horizon; clamped.
  void set_horizon(int horizon) { horizon_ = std::clamp(horizon, 1, max_horizon); }
  int horizon() const { return horizon_; }
  DdpSettings& settings() { return settings_; }
  const DdpSettings& settings() const { return settings_; }

  // Initial guess of the controls (e.g. zeros before the first solve).
  void set_controls(const Control& u) {
    for (auto& ui : current().us) ui = u;
    trajectory_valid_ = shifted_ = false;
  }
  void set_control(int t, const Control& u) {
    current().us[t] = u;
    trajectory_valid_ = shifted_ = false;
  }

  // Warm start for the next tick of an MPC: drop u0, repeat the last control, and shift
  // the gains with them. After a usable solve, the states and knot data shift too and the
  // new last knot is predicted with the repeated control: the next solve() can then take
  // its first step from this trajectory (settings().linearise_at_shifted_trajectory).
  void shift() {
    Trajectory& cur = current();
    for (int t = 0; t + 1 < horizon_; ++t) {
      cur.us[t] = cur.us[t + 1];
      k_[t] = k_[t + 1];
      K_[t] = K_[t + 1];
    }
    shifted_ = false;
    if (!trajectory_valid_) return;
    for (int t = 0; t < horizon_; ++t) {
      cur.xs[t] = cur.xs[t + 1];
      cur.data[t] = cur.data[t + 1];
    }
    const int last = horizon_ - 1;
    // Knot `last` held terminal data; it is a running knot now. (Knot data depend only on
    // (x, u), not on references or weights: see DdpProblem.)
    const double running = problem_->running_cost(last, cur.xs[last], cur.us[last], cur.data[last]);
    cur.xs[horizon_] = problem_->dynamics(last, cur.xs[last], cur.us[last]);
    const double terminal = problem_->terminal_cost(cur.xs[horizon_], cur.data[horizon_]);
    // A new last knot past a bound has no usable data (its cost stopped before the
    // model): the next solve starts from a rollout instead.
    shifted_ = std::isfinite(running + terminal);
  }

  // Solve from x0 with the stored controls as initial guess.
  const DdpStatistics& solve(const State& x0) {
    const auto start = std::chrono::steady_clock::now();
    stats_ = DdpStatistics{};
    recorded_costs_ = 0;
    mu_ = 0.0;
    const bool from_shifted = shifted_ && settings_.linearise_at_shifted_trajectory;
    shifted_ = false;
    passes_ = 0;
    capped_ = false;
    if ((from_shifted && solve_from_shifted(x0)) || start_rollout(x0)) {
      while (stats_.iterations < settings_.max_iterations && !converged_) {
        if (!pass_allowed()) {
          capped_ = true;
          break;
        }
        if (!iterate()) break;
      }
      if (stats_.status == DdpStatus::kConverged && !converged_ &&
          (stats_.iterations >= settings_.max_iterations || capped_)) {
        stats_.status = DdpStatus::kIterationCap;
      }
    }
    stats_.backward_passes = passes_;
    stats_.cost = cost_;
    stats_.regularisation = mu_;
    stats_.solve_time_us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    return stats_;
  }

  // The two halves of solve(), public for benchmarks and tests that time or inspect one
  // iteration. start_solve() rolls out the stored controls from x0; iterate() does one
  // backward pass and one line search and returns false when the solve should stop
  // (converged, or no descent found).
  bool start_solve(const State& x0) {
    passes_ = 0;
    capped_ = false;
    return start_rollout(x0);
  }
  // start_solve() without resetting the pass count: solve() counts the pass of a shifted
  // step it did not keep.
  bool start_rollout(const State& x0) {
    converged_ = false;
    stats_ = DdpStatistics{};
    recorded_costs_ = 0;
    mu_ = 0.0;
    trajectory_valid_ = false;
    current().xs[0] = x0;
    if (!x0.allFinite()) {
      stats_.status = DdpStatus::kNonFinite;
      return false;
    }
    if constexpr (Problem::constant_dynamics) {
      // Once per solve, not per knot: the problem's dt may have been reconfigured.
      problem_->dynamics_derivatives(0, x0, current().us[0], fx_[0], fu_[0]);
    }
    cost_ = rollout_open_loop(current());
    if (!std::isfinite(cost_)) {
      // The shifted guess may run into a limit that moved; zero controls are the
      // problem-independent second guess.
      for (int t = 0; t < horizon_; ++t) current().us[t].setZero();
      cost_ = rollout_open_loop(current());
    }
    if constexpr (requires(const Problem& p, const State& x) { p.fallback_control(0, x); }) {
      // Third guess, from the problem: a closed-loop safe law (e.g. braking).
      if (!std::isfinite(cost_)) cost_ = rollout_fallback(current());
    }
    stats_.initial_cost = cost_;
    record_cost(cost_);
    if (std::isnan(cost_)) {
      stats_.status = DdpStatus::kNonFinite;
      return false;
    }
    if (!std::isfinite(cost_)) {
      stats_.status = DdpStatus::kInfeasibleStart;
      return false;
    }
    stats_.status = DdpStatus::kConverged;
    trajectory_valid_ = true;
    return true;
  }

  // The first step of a warm-started solve, taken from the shifted previous solution
  // (x_bar, u_bar) instead of from a fresh rollout of its controls: its knot data are
  // already there, so the backward pass needs no model evaluation, and the forward pass
  // starts from the measured x0, u = u_bar + alpha k + K (x - x_bar), which is DDP's
  // forward pass with an initial defect x0 - x_bar_0. This is the real-time iteration of
  // nonlinear MPC (Diehl et al.): one Gauss-Newton step on a linearisation that is one
  // tick old. The full step is kept if its rollout is finite and, when the problem can
  // price the shifted plan from its knot data, decreases the cost enough (below); the
  // usual iterations then continue from it until converged or at the cap. Returns
  // false, leaving the stored controls untouched, when the step is not kept (an
  // indefinite Quu, a barrier crossed, too little decrease): solve() then starts over
  // from a rollout of the shifted controls, as without this option.
  bool solve_from_shifted(const State& x0) {
    converged_ = false;
    if (!x0.allFinite()) return false;
    if constexpr (Problem::constant_dynamics) {
      problem_->dynamics_derivatives(0, x0, current().us[0], fx_[0], fu_[0]);
    }
    problem_->terminal_cost_derivatives(current().xs[horizon_], current().data[horizon_], derivatives_[horizon_]);
    running_derivatives_ready_ = false;
    if (!backward_pass()) return false;
    // What the quadratic model predicts for the full step from x0: the cost of the
    // shifted trajectory (from its knot data, under the current references), the
    // expected change dv1 + dv2, and the value function's expansion in the initial
    // defect. Without the problem's *_from_data costs there is no prediction.
    double predicted = std::numeric_limits<double>::quiet_NaN();
    if constexpr (requires(const Problem& p, const State& x, const Control& u, const KnotData& d) {
                    p.running_cost_from_data(0, x, u, d);
                    p.terminal_cost_from_data(x, d);
                  }) {
      const Trajectory& cur = current();
      double baseline = problem_->terminal_cost_from_data(cur.xs[horizon_], cur.data[horizon_]);
      for (int t = 0; t < horizon_; ++t) baseline += problem_->running_cost_from_data(t, cur.xs[t], cur.us[t], cur.data[t]);
      const State defect = x0 - cur.xs[0];
      predicted = baseline + dv1_ + dv2_ + vx0_.dot(defect) + 0.5 * defect.dot(vxx0_ * defect);
    }
    // One full step. With a prediction it must also pass the Armijo test against the
    // old plan's predicted cost from x0 (predicted + expected decrease): a one-tick-old
    // linearisation near a barrier can be poor, and a step accepted without a decrease
    // test would start the iterations from a worse point than the shifted controls.
    const double trial_cost = rollout_closed_loop(1.0, x0);
    ++stats_.line_search_trials;
    const double expected = -(dv1_ + dv2_);
    if (!std::isfinite(trial_cost) ||
        (std::isfinite(predicted) && trial_cost > predicted + (1.0 - settings_.armijo) * expected)) {
      return false;
    }
    accept_trial(trial_cost);
    trajectory_valid_ = true;
    stats_.from_shifted = true;
    stats_.predicted_cost = predicted;
    stats_.initial_cost = trial_cost;
    stats_.status = DdpStatus::kConverged;
    stats_.iterations = 1;
    stats_.last_step = 1.0;
    stats_.expected_decrease = expected;
    // Converged as in iterate(): a small step, or a full step that landed where the
    // model said (the common warm-started tick, which then costs one backward pass and
    // one rollout).
    const bool small = expected_decrease_converged(expected, cost_, stats_.step_norm, settings_);
    const bool model_exact = std::isfinite(predicted) && model_agrees(trial_cost - predicted, expected, settings_);
    converged_ = small || model_exact;
    return true;
  }

  bool iterate() {
    problem_->terminal_cost_derivatives(current().xs[horizon_], current().data[horizon_], derivatives_[horizon_]);
    running_derivatives_ready_ = false;
    // Backward pass, with Levenberg-Marquardt increases until Quu is positive definite
    // (each retry a pass under max_passes).
    while (!backward_pass()) {
      if (!increase_regularisation()) {
        stats_.status = DdpStatus::kNoDescent;
        return false;
      }
      if (!pass_allowed()) {
        capped_ = true;
        return false;
      }
    }
    ++stats_.iterations;
    stats_.expected_decrease = -(dv1_ + dv2_);
    if (expected_decrease_converged(stats_.expected_decrease, cost_, stats_.step_norm, settings_)) {
      converged_ = true;
      stats_.status = DdpStatus::kConverged;
      return false;
    }
    double alpha = 1.0;
    for (int step = 0; step < settings_.max_line_search_steps; ++step, alpha *= 0.5) {
      const double trial_cost = rollout_closed_loop(alpha);
      ++stats_.line_search_trials;
      const double expected = -(alpha * dv1_ + alpha * alpha * dv2_);
      if (std::isfinite(trial_cost) && cost_ - trial_cost >= settings_.armijo * expected) {
        const double gained = cost_ - trial_cost;
        accept_trial(trial_cost);
        stats_.last_step = alpha;
        decrease_regularisation();
        // A full Newton step that gained less than the tolerance: the next backward pass
        // would only confirm convergence, so save it (half the cost of a warm MPC tick).
        const bool small = small_full_step(gained, cost_, settings_);
        const bool model_exact = model_agrees(gained - expected, expected, settings_);
        if (alpha == 1.0 && (small || model_exact)) {
          converged_ = true;
          stats_.status = DdpStatus::kConverged;
          return false;
        }
        return true;
      }
    }
    // No step along this model decreased the cost: trust it less and try again next
    // iteration, or give up if mu has already grown out of range.
    if (!increase_regularisation()) {
      stats_.status = DdpStatus::kNoDescent;
      return false;
    }
    return true;
  }

  // Results of the last solve.
  const DdpStatistics& statistics() const { return stats_; }
  double cost() const { return cost_; }
  const State& state(int t) const { return current().xs[t]; }
  const Control& control(int t) const { return current().us[t]; }
  const Gain& feedback_gain(int t) const { return K_[t]; }
  const Control& feedforward(int t) const { return k_[t]; }
  const KnotData& knot_data(int t) const { return current().data[t]; }
  // Cost after the initial rollout and after each accepted iteration.
  int recorded_costs() const { return recorded_costs_; }
  double recorded_cost(int i) const { return costs_[i]; }

 private:
  // Two trajectories: the current one and the line-search trial; accepting a trial
  // flips the index instead of copying.
  struct Trajectory {
    std::array<State, max_horizon + 1> xs{};
    std::array<Control, max_horizon> us{};
    std::array<KnotData, max_horizon + 1> data{};
  };

  double rollout_open_loop(Trajectory& traj) const {
    auto& xs = traj.xs;
    auto& us = traj.us;
    auto& data = traj.data;
    double total = 0.0;
    for (int t = 0; t < horizon_; ++t) {
      total += problem_->running_cost(t, xs[t], us[t], data[t]);
      if (!(total < std::numeric_limits<double>::infinity())) return total;
      xs[t + 1] = problem_->dynamics(t, xs[t], us[t]);
    }
    return total + problem_->terminal_cost(xs[horizon_], data[horizon_]);
  }

  double rollout_fallback(Trajectory& traj) const {
    double total = 0.0;
    for (int t = 0; t < horizon_; ++t) {
      traj.us[t] = problem_->fallback_control(t, traj.xs[t]);
      total += problem_->running_cost(t, traj.xs[t], traj.us[t], traj.data[t]);
      if (!(total < std::numeric_limits<double>::infinity())) return total;
      traj.xs[t + 1] = problem_->dynamics(t, traj.xs[t], traj.us[t]);
    }
    return total + problem_->terminal_cost(traj.xs[horizon_], traj.data[horizon_]);
  }

  // u = u_bar + alpha k + K (x - x_bar), into the trial buffers. Stops at the first
  // infinite (or NaN) cost: the rest of the rollout cannot save it.
  double rollout_closed_loop(double alpha) { return rollout_closed_loop(alpha, current().xs[0]); }
  double rollout_closed_loop(double alpha, const State& x0) {
    const Trajectory& cur = current();
    Trajectory& tr = trial();
    double total = 0.0;
    tr.xs[0] = x0;
    for (int t = 0; t < horizon_; ++t) {
      tr.us[t].noalias() = cur.us[t] + alpha * k_[t];
      tr.us[t].noalias() += K_[t] * (tr.xs[t] - cur.xs[t]);
      total += problem_->running_cost(t, tr.xs[t], tr.us[t], tr.data[t]);
      if (!(total < std::numeric_limits<double>::infinity())) return std::numeric_limits<double>::infinity();
      tr.xs[t + 1] = problem_->dynamics(t, tr.xs[t], tr.us[t]);
    }
    total += problem_->terminal_cost(tr.xs[horizon_], tr.data[horizon_]);
    return total < std::numeric_limits<double>::infinity() ? total : std::numeric_limits<double>::infinity();
  }

  void accept_trial(double trial_cost) {
    current_ = 1 - current_;
    cost_ = trial_cost;
    record_cost(cost_);
  }

  // The running-cost (and, if not constant, dynamics) derivatives of the current
  // trajectory, once per iteration (a backward pass retried with more regularisation
  // reuses them).
  void compute_running_derivatives() {
    if (running_derivatives_ready_) return;
    running_derivatives_ready_ = true;
    const Trajectory& cur = current();
    for (int t = 0; t < horizon_; ++t) {
      problem_->running_cost_derivatives(t, cur.xs[t], cur.us[t], cur.data[t], derivatives_[t]);
      if constexpr (!Problem::constant_dynamics) {
        problem_->dynamics_derivatives(t, cur.xs[t], cur.us[t], fx_[t], fu_[t]);
      }
    }
  }

  const StateMatrix& fx(int t) const {
    if constexpr (Problem::constant_dynamics) { (void)t; return fx_[0]; } else { return fx_[t]; }
  }
  const InputMatrix& fu(int t) const {
    if constexpr (Problem::constant_dynamics) { (void)t; return fu_[0]; } else { return fu_[t]; }
  }

  // Does the problem declare its dynamics an exact double integrator
  // x = (p, v), p+ = p + h v + h^2/2 u, v+ = v + h u (nx = 2 nu)? Then the products with
  // A and B reduce to a few nu x nu block operations (see propagate()).
  static constexpr bool kDoubleIntegrator = [] {
    if constexpr (requires { Problem::double_integrator; }) {
      return Problem::double_integrator && nx == 2 * nu && Problem::constant_dynamics;
    } else {
      return false;
    }
  }();
  using Block = Eigen::Matrix<double, nu, nu>;

  // Q = l + V o f: the quadratic model of the cost-to-go at knot t, seen from (x, u).
  void propagate(int t, const Derivatives& d, const Eigen::Matrix<double, nx, 1>& vx,
                 const StateMatrix& vxx, Eigen::Matrix<double, nx, 1>& qx, Control& qu,
                 StateMatrix& qxx, Block& quu, Gain& qux) const {
    if constexpr (kDoubleIntegrator) {
      // A = [I hI; 0 I], B = [cI; hI], c = h^2/2, V = [P R; R^T S], Vx = [a; b]:
      //   A^T Vx    = [a; h a + b]                   B^T Vx = c a + h b
      //   A^T V A   = [P, hP + R; hP + R^T, h^2 P + h (R + R^T) + S]
      //   B^T V B   = c^2 P + c h (R + R^T) + h^2 S
      //   B^T V A   = [cP + h R^T, c h P + c R + h^2 R^T + h S]
      const double h = fu(t)(nu, 0);
      const double c = fu(t)(0, 0);
      const auto a = vx.template head<nu>();
      const auto b = vx.template tail<nu>();
      const Block P = vxx.template topLeftCorner<nu, nu>();
      const Block R = vxx.template topRightCorner<nu, nu>();
      const Block S = vxx.template bottomRightCorner<nu, nu>();
      const Block Rt = R.transpose();
      qx.template head<nu>() = d.lx.template head<nu>() + a;
      qx.template tail<nu>() = d.lx.template tail<nu>() + h * a + b;
      qu = d.lu + c * a + h * b;
      const Block hP_R = h * P + R;
      qxx.template topLeftCorner<nu, nu>() = d.lxx.template topLeftCorner<nu, nu>() + P;
      qxx.template topRightCorner<nu, nu>() = d.lxx.template topRightCorner<nu, nu>() + hP_R;
      qxx.template bottomLeftCorner<nu, nu>() = d.lxx.template bottomLeftCorner<nu, nu>() + hP_R.transpose();
      qxx.template bottomRightCorner<nu, nu>() =
          d.lxx.template bottomRightCorner<nu, nu>() + (h * h) * P + h * (R + Rt) + S;
      quu = d.luu + (c * c) * P + (c * h) * (R + Rt) + (h * h) * S;
      const Block cP_hRt = c * P + h * Rt;
      qux.template leftCols<nu>() = d.lux.template leftCols<nu>() + cP_hRt;
      qux.template rightCols<nu>() = d.lux.template rightCols<nu>() + h * cP_hRt + c * R + h * S;
    } else {
      const StateMatrix& A = fx(t);
      const InputMatrix& B = fu(t);
      const StateMatrix vxx_a = vxx * A;
      const InputMatrix vxx_b = vxx * B;
      qx.noalias() = d.lx + A.transpose() * vx;
      qu.noalias() = d.lu + B.transpose() * vx;
      qxx.noalias() = d.lxx + A.transpose() * vxx_a;
      quu.noalias() = d.luu + B.transpose() * vxx_b;
      qux.noalias() = d.lux + B.transpose() * vxx_a;
    }
  }

  // k = -M^-1 qu, K = -M^-1 qux for M = Quu + mu I; false if M is not positive definite.
  // nu = 2 in closed form (Sylvester's criterion and the adjugate): Eigen's LLT solve on
  // a 2 x nx right-hand side goes through its blocked triangular solver, which costs more
  // than the whole rest of a knot.
  static bool solve_gains(const Block& m, const Control& qu, const Gain& qux, Control& k, Gain& K) {
    if constexpr (nu == 2) {
      const double det = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
      if (!(m(0, 0) > 0.0) || !(det > 1e-300)) return false;
      const double inv_det = 1.0 / det;
      Block inv;
      inv << m(1, 1) * inv_det, -m(0, 1) * inv_det, -m(1, 0) * inv_det, m(0, 0) * inv_det;
      k.noalias() = -inv * qu;
      K.noalias() = -inv * qux;
    } else {
      const Eigen::LLT<Block> llt(m);
      if (llt.info() != Eigen::Success) return false;
      const Block inv = llt.solve(Block::Identity());
      k.noalias() = -inv * qu;
      K.noalias() = -inv * qux;
    }
    return k.allFinite() && K.allFinite();
  }

  // Riccati recursion of the local LQR (Gauss-Newton: the problem's lxx is what it is;
  // no second-order dynamics terms). Returns false if some Quu + mu I is not positive
  // definite.
  bool backward_pass() {
    ++passes_;
    Eigen::Matrix<double, nx, 1> vx = derivatives_[horizon_].lx;
    StateMatrix vxx = derivatives_[horizon_].lxx;
    dv1_ = 0.0;
    dv2_ = 0.0;
    double gradient = 0.0, step = 0.0;
    Eigen::Matrix<double, nx, 1> qx;
    Control qu;
    StateMatrix qxx;
    Block quu;
    Gain qux;
    if constexpr (kDoubleIntegrator && nu == 2) {
      if (!force_generic_) {
        compute_running_derivatives();
        vx0_ = vx;  // in: the terminal cost's expansion; out: V at the first knot
        vxx0_ = vxx;
        return backward_pass_double_integrator_2(vx0_, vxx0_);
      }
    }
    compute_running_derivatives();
    for (int t = horizon_ - 1; t >= 0; --t) {
      propagate(t, derivatives_[t], vx, vxx, qx, qu, qxx, quu, qux);
      Block quu_reg = quu;
      quu_reg.diagonal().array() += mu_;
      if (!solve_gains(quu_reg, qu, qux, k_[t], K_[t])) return false;
      const Control& k = k_[t];
      const Gain& K = K_[t];
      if (mu_ == 0.0) {
        // Quu K = -Qux, so the general update below collapses to Qxx + Qux^T K, which is
        // symmetric (= Qxx - Qux^T Quu^-1 Qux): compute one triangle and mirror it.
        vx.noalias() = qx + qux.transpose() * k;
        for (int i = 0; i < nx; ++i) {
          for (int j = i; j < nx; ++j) {
            double v = qxx(i, j);
            for (int r = 0; r < nu; ++r) v += qux(r, i) * K(r, j);
            vxx(i, j) = v;
            vxx(j, i) = v;
          }
        }
      } else {
        // Value update with the unregularised Quu (Tassa, Erez, Todorov 2012): exact for
        // the step actually taken, even when mu > 0.
        const Gain quu_K = quu * K;
        vx.noalias() = qx + K.transpose() * (quu * k + qu) + qux.transpose() * k;
        vxx.noalias() = qxx + K.transpose() * quu_K + K.transpose() * qux + qux.transpose() * K;
        vxx = 0.5 * (vxx + vxx.transpose()).eval();
      }
      dv1_ += k.dot(qu);
      dv2_ += 0.5 * k.dot(quu * k);
      gradient = std::max(gradient, qu.template lpNorm<Eigen::Infinity>());
      step = std::max(step, k.cwiseProduct(inverse_control_scale_).template lpNorm<Eigen::Infinity>());
    }
    stats_.gradient_norm = gradient;
    stats_.step_norm = step;
    vx0_ = vx;
    vxx0_ = vxx;
    return true;
  }

  // The backward pass of the 4 x 2 double integrator (the VSA problem), plain or
  // regularised: double_integrator_pass.hpp, the equations of propagate() and of the value
  // updates above on 2 x 2 blocks (the lockstep kernel runs the same code on lanes). This
  // pass is the largest part of an MPC iteration: Eigen's 2 x 2 blocks spent most of their
  // time shuffling transposes.
  struct KnotView {  // a knot's derivatives as double_integrator_pass reads them
    static constexpr bool kCoupled = true;
    const Derivatives* d;
    double lx(int i) const { return d->lx[i]; }
    double lu(int j) const { return d->lu[j]; }
    double luu0() const { return d->luu(0, 0); }
    double luu1() const { return d->luu(1, 1); }
    double luu01() const { return 0.5 * (d->luu(0, 1) + d->luu(1, 0)); }
    double lux(int a, int j) const { return d->lux(a, j); }
    double lxx00() const { return d->lxx(0, 0); }
    double l01() const { return 0.5 * (d->lxx(0, 1) + d->lxx(1, 0)); }
    double lxx11() const { return d->lxx(1, 1); }
    double lxx22() const { return d->lxx(2, 2); }
    double l23() const { return 0.5 * (d->lxx(2, 3) + d->lxx(3, 2)); }
    double lxx33() const { return d->lxx(3, 3); }
    double lpv(int i, int j) const { return d->lxx(i, j); }
  };
  bool backward_pass_double_integrator_2(Eigen::Matrix<double, nx, 1>& vx, StateMatrix& vxx) {
    double vx_in[4], vxx_in[4][4];
    for (int i = 0; i < 4; ++i) {
      vx_in[i] = vx[i];
      for (int j = 0; j < 4; ++j) vxx_in[i][j] = vxx(i, j);
    }
    const auto knot = [this](int t) { return KnotView{&derivatives_[t]}; };
    const auto store = [this](int t, double k0, double k1, double K00, double K01, double K02, double K03,
                              double K10, double K11, double K12, double K13) {
      k_[t] << k0, k1;
      K_[t] << K00, K01, K02, K03, K10, K11, K12, K13;
    };
    PassValue<double> v;
    const double h = fu(0)(2, 0), c = fu(0)(0, 0);
    const double* scale = inverse_control_scale_.data();
    const bool ok = mu_ == 0.0
                        ? double_integrator_pass<double>(horizon_, h, c, vx_in, vxx_in, knot, scale, store, v)
                        : regularised_double_integrator_pass<double>(mu_, horizon_, h, c, vx_in, vxx_in, knot,
                                                                     scale, store, v);
    if (!ok) return false;
    dv1_ = v.dv1;
    dv2_ = v.dv2;
    for (int i = 0; i < 4; ++i) {
      vx[i] = v.vx[i];
      for (int j = 0; j < 4; ++j) vxx(i, j) = v.vxx[i][j];
    }
    stats_.gradient_norm = v.gradient;
    stats_.step_norm = v.step;
    return true;
  }

 public:
  // For tests: force the generic (Eigen block) backward pass even where the scalar one
  // applies, to check that both give the same gains; and the Levenberg-Marquardt mu of
  // the next iterate() (start_solve() resets it to 0).
  void set_generic_backward_pass(bool on) { force_generic_ = on; }
  void set_regularisation(double mu) { mu_ = mu; }

 private:
  bool force_generic_ = false;
  bool running_derivatives_ready_ = false;
  bool trajectory_valid_ = false;  // current() holds a feasible rollout with its knot data
  bool shifted_ = false;           // ... shifted by shift() since the last solve

  bool increase_regularisation() { return ocp::increase_regularisation(mu_, settings_); }
  void decrease_regularisation() { ocp::decrease_regularisation(mu_, settings_); }

  void record_cost(double c) {
    if (recorded_costs_ < kMaxRecordedCosts) costs_[recorded_costs_++] = c;
  }

  const Problem* problem_;
  DdpSettings settings_;
  int horizon_ = max_horizon;

  std::array<Trajectory, 2> trajectories_{};
  int current_ = 0;
  Trajectory& current() { return trajectories_[current_]; }
  const Trajectory& current() const { return trajectories_[current_]; }
  Trajectory& trial() { return trajectories_[1 - current_]; }
  std::array<Derivatives, max_horizon + 1> derivatives_{};
  std::array<Control, max_horizon> k_{};
  std::array<Gain, max_horizon> K_{};
  static constexpr int kDynamicsSlots = Problem::constant_dynamics ? 1 : max_horizon;
  std::array<StateMatrix, kDynamicsSlots> fx_{};
  std::array<InputMatrix, kDynamicsSlots> fu_{};

  Control inverse_control_scale_ = Control::Ones();
  double cost_ = 0.0;
  double mu_ = 0.0;
  double dv1_ = 0.0, dv2_ = 0.0;
  // Gradient and Hessian of the value function at the first knot, after the last
  // backward pass (for the cost predicted from a shifted trajectory).
  Eigen::Matrix<double, nx, 1> vx0_ = Eigen::Matrix<double, nx, 1>::Zero();
  StateMatrix vxx0_ = StateMatrix::Zero();
  bool converged_ = false;
  // Backward passes of this solve (the failed shifted step's included), and whether
  // max_passes stopped it.
  int passes_ = 0;
  bool capped_ = false;
  bool pass_allowed() const { return settings_.max_passes <= 0 || passes_ < settings_.max_passes; }
  DdpStatistics stats_;
  std::array<double, kMaxRecordedCosts> costs_{};
  int recorded_costs_ = 0;
};

}  // namespace sotvsa::ocp
