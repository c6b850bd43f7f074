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
// The solver knows the problem only through a small static interface (models separate
// from solvers, as in Crocoddyl, but by template: a 4 x 2 problem at 10 kHz cannot afford
// indirection per knot). Problem must provide:
//
//   static constexpr int nx, nu, max_horizon;
//   static constexpr bool constant_dynamics;   // fx, fu the same at every knot
//   struct KnotData;                           // what a cost evaluation caches for its
//                                              // derivatives (Crocoddyl's Data)
//   State  dynamics(int t, const State& x, const Control& u) const;
//   void   dynamics_derivatives(int t, const State& x, const Control& u,
//                               StateMatrix& fx, InputMatrix& fu) const;
//   double running_cost(int t, const State& x, const Control& u, KnotData& d) const;
//   void   running_cost_derivatives(int t, const State& x, const Control& u,
//                                   const KnotData& d, CostDerivatives& out) const;
//   double terminal_cost(const State& x, KnotData& d) const;
//   void   terminal_cost_derivatives(const State& x, const KnotData& d,
//                                    CostDerivatives& out) const;   // lx, lxx only
//   (optional) Control fallback_control(int t, const State& x) const;  // a safe law,
//                                              // rolled out when the guesses are infinite
//   (optional) static constexpr bool double_integrator;  // x = (p, v), nx = 2 nu,
//                                              // p+ = p + h v + h^2/2 u, v+ = v + h u:
//                                              // block formulas replace A, B products
//
// Costs return +inf for an infeasible point. Everything is fixed-size and stored in the
// solver: solve() allocates nothing and throws nothing.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

namespace sotvsa::vsa {

template <int NX, int NU>
struct CostDerivatives {
  Eigen::Matrix<double, NX, 1> lx;
  Eigen::Matrix<double, NU, 1> lu;
  Eigen::Matrix<double, NX, NX> lxx;
  Eigen::Matrix<double, NU, NU> luu;
  Eigen::Matrix<double, NU, NX> lux;
};

struct DdpSettings {
  int max_iterations = 50;          // the paper's cap
  // Converged when the expected decrease of a full step is below
  // expected_decrease_tolerance + relative_tolerance * cost [cost units].
  double expected_decrease_tolerance = 1e-9;
  double relative_tolerance = 0.0;
  // Also converged when the Newton step is below the control resolution:
  // max_t max_i |k_t,i| / control_scale_i < step_tolerance (0 = off). Unlike a cost
  // tolerance this does not depend on how large an unreachable reference makes the cost.
  double step_tolerance = 0.0;
  // Also converged when a full step (alpha = 1) gained less than the cost tolerance.
  bool stop_on_small_full_step = false;
  // Also converged after a full step whose actual decrease matched the quadratic model's
  // prediction within this relative error (0 = off): the model was exact enough that the
  // step landed on its minimum, so the confirming backward pass is skipped. This is the
  // warm-started MPC's common case (one step per tick).
  double model_agreement_tolerance = 0.0;
  double armijo = 0.1;              // accept if actual >= armijo * expected decrease
  int max_line_search_steps = 10;   // alpha = 1, 1/2, ... 1/2^9
  double regularisation_min = 1e-9; // below this mu snaps to 0 (pure Gauss-Newton)
  double regularisation_max = 1e9;  // above this the solve gives up
  double regularisation_factor = 10.0;
};

enum class DdpStatus {
  kConverged,          // expected decrease below tolerance
  kIterationCap,       // stopped at max_iterations, still improving
  kNoDescent,          // line search and regularisation found no better point; the
                       // returned trajectory is the last accepted one (feasible)
  kInfeasibleStart,    // even the initial rollout was infinite: nothing usable
  kNonFinite,          // a NaN appeared (bad input): nothing usable
};

struct DdpStatistics {
  int iterations = 0;              // accepted or attempted iterations
  double initial_cost = 0.0;
  double cost = 0.0;
  double expected_decrease = 0.0;  // of the last backward pass, full step
  double gradient_norm = 0.0;      // max_t |Qu_t|_inf of the last backward pass
  double step_norm = 0.0;          // max_t max_i |k_t,i| / control_scale_i, last pass
  double regularisation = 0.0;
  double last_step = 0.0;          // line-search step alpha of the last accepted iteration
  int line_search_trials = 0;      // rollouts tried by all line searches of the solve
  double solve_time_us = 0.0;
  DdpStatus status = DdpStatus::kConverged;
  bool usable() const { return status != DdpStatus::kInfeasibleStart && status != DdpStatus::kNonFinite; }
};

template <class Problem>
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
  void set_controls(const Control& u) { for (auto& ui : current().us) ui = u; }
  void set_control(int t, const Control& u) { current().us[t] = u; }

  // Warm start for the next tick of an MPC: drop u0, repeat the last control, and shift
  // the gains with them (the gains are not used by solve() but keep their meaning).
  void shift() {
    auto& us = current().us;
    for (int t = 0; t + 1 < horizon_; ++t) {
      us[t] = us[t + 1];
      k_[t] = k_[t + 1];
      K_[t] = K_[t + 1];
    }
  }

  // Solve from x0 with the stored controls as initial guess.
  const DdpStatistics& solve(const State& x0) {
    const auto start = std::chrono::steady_clock::now();
    stats_ = DdpStatistics{};
    recorded_costs_ = 0;
    mu_ = 0.0;
    if (start_solve(x0)) {
      while (stats_.iterations < settings_.max_iterations) {
        if (!iterate()) break;
      }
      if (stats_.status == DdpStatus::kConverged && stats_.iterations >= settings_.max_iterations &&
          !converged_) {
        stats_.status = DdpStatus::kIterationCap;
      }
    }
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
    converged_ = false;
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
    return true;
  }

  bool iterate() {
    compute_derivatives();
    // Backward pass, with Levenberg-Marquardt increases until Quu is positive definite.
    while (!backward_pass()) {
      if (!increase_regularisation()) {
        stats_.status = DdpStatus::kNoDescent;
        return false;
      }
    }
    ++stats_.iterations;
    stats_.expected_decrease = -(dv1_ + dv2_);
    if (stats_.expected_decrease < settings_.expected_decrease_tolerance + settings_.relative_tolerance * cost_ ||
        stats_.step_norm < settings_.step_tolerance) {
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
        const bool small = settings_.stop_on_small_full_step &&
                           gained < settings_.expected_decrease_tolerance + settings_.relative_tolerance * cost_;
        const bool model_exact = settings_.model_agreement_tolerance > 0.0 &&
                                 std::abs(gained - expected) <= settings_.model_agreement_tolerance * expected;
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
  double rollout_closed_loop(double alpha) {
    const Trajectory& cur = current();
    Trajectory& tr = trial();
    double total = 0.0;
    tr.xs[0] = cur.xs[0];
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

  void compute_derivatives() {
    const Trajectory& cur = current();
    for (int t = 0; t < horizon_; ++t) {
      problem_->running_cost_derivatives(t, cur.xs[t], cur.us[t], cur.data[t], derivatives_[t]);
      if constexpr (!Problem::constant_dynamics) {
        problem_->dynamics_derivatives(t, cur.xs[t], cur.us[t], fx_[t], fu_[t]);
      }
    }
    problem_->terminal_cost_derivatives(cur.xs[horizon_], cur.data[horizon_], derivatives_[horizon_]);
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
      if (mu_ == 0.0 && !force_generic_) return backward_pass_double_integrator_2(vx, vxx);
    }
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
    return true;
  }

  // The backward pass of the 4 x 2 double integrator (the VSA problem) without
  // regularisation: the same equations as propagate() and the mu = 0 value update
  // above, on 2 x 2 blocks kept in registers across knots instead of blocks of 4 x 4
  // matrices (this pass is most of an MPC tick). test_vsa_ddp checks it against the
  // generic path.
  bool backward_pass_double_integrator_2(Eigen::Matrix<double, nx, 1>& vx, StateMatrix& vxx) {
    using M2 = Eigen::Matrix2d;
    using V2 = Eigen::Vector2d;
    const double h = fu(0)(2, 0), c = fu(0)(0, 0);
    double gradient = 0.0, step = 0.0;
    // V = [P R; R^T S], Vx = [a; b], held as 2 x 2 blocks so that Eigen's SSE2 packets
    // (two doubles) do the arithmetic column by column.
    M2 P = vxx.template topLeftCorner<2, 2>(), R = vxx.template topRightCorner<2, 2>(),
       S = vxx.template bottomRightCorner<2, 2>();
    V2 a = vx.template head<2>(), b = vx.template tail<2>();
    for (int t = horizon_ - 1; t >= 0; --t) {
      const Derivatives& d = derivatives_[t];
      const M2 Rt = R.transpose();
      // Q blocks (see propagate()).
      const V2 qx_p = d.lx.template head<2>() + a;
      const V2 qx_v = d.lx.template tail<2>() + h * a + b;
      const V2 qu = d.lu + c * a + h * b;
      const M2 hP_R = h * P + R;
      const M2 q_pp = d.lxx.template topLeftCorner<2, 2>() + P;
      const M2 q_pv = d.lxx.template topRightCorner<2, 2>() + hP_R;
      const M2 q_vv = d.lxx.template bottomRightCorner<2, 2>() + h * (hP_R + Rt) + S;
      const M2 cP_hRt = c * P + h * Rt;
      const M2 quu = d.luu + c * cP_hRt + h * (c * R + h * S);
      const M2 qux_p = d.lux.template leftCols<2>() + cP_hRt;
      const M2 qux_v = d.lux.template rightCols<2>() + h * cP_hRt + c * R + h * S;
      // Closed-form inverse (Sylvester: quu(0,0) > 0, det > 0).
      const double det = quu(0, 0) * quu(1, 1) - quu(0, 1) * quu(1, 0);
      if (!(quu(0, 0) > 0.0) || !(det > 1e-300)) return false;
      M2 inv;
      inv << quu(1, 1), -quu(0, 1), -quu(1, 0), quu(0, 0);
      inv *= -1.0 / det;  // -Quu^-1
      const V2 k = inv * qu;
      const M2 K_p = inv * qux_p, K_v = inv * qux_v;
      if (!std::isfinite(k.sum()) || !std::isfinite(K_p.sum() + K_v.sum())) return false;
      k_[t] = k;
      K_[t].template leftCols<2>() = K_p;
      K_[t].template rightCols<2>() = K_v;
      // V <- Qxx + Qux^T K, Vx <- Qx + Qux^T k.
      a = qx_p + qux_p.transpose() * k;
      b = qx_v + qux_v.transpose() * k;
      P = q_pp + qux_p.transpose() * K_p;
      R = q_pv + qux_p.transpose() * K_v;
      S = q_vv + qux_v.transpose() * K_v;
      dv1_ += k.dot(qu);
      dv2_ += 0.5 * k.dot(quu * k);
      gradient = std::max(gradient, qu.cwiseAbs().maxCoeff());
      step = std::max(step, k.cwiseProduct(inverse_control_scale_).cwiseAbs().maxCoeff());
    }
    vx.template head<2>() = a;
    vx.template tail<2>() = b;
    vxx.template topLeftCorner<2, 2>() = P;
    vxx.template topRightCorner<2, 2>() = R;
    vxx.template bottomLeftCorner<2, 2>() = R.transpose();
    vxx.template bottomRightCorner<2, 2>() = S;
    stats_.gradient_norm = gradient;
    stats_.step_norm = step;
    return true;
  }

 public:
  // For tests: force the generic (Eigen block) backward pass even where the scalar one
  // applies, to check that both give the same gains.
  void set_generic_backward_pass(bool on) { force_generic_ = on; }

 private:
  bool force_generic_ = false;

  bool increase_regularisation() {
    mu_ = std::max(mu_ * settings_.regularisation_factor, settings_.regularisation_min * settings_.regularisation_factor);
    return mu_ <= settings_.regularisation_max;
  }
  void decrease_regularisation() {
    mu_ /= settings_.regularisation_factor;
    if (mu_ < settings_.regularisation_min) mu_ = 0.0;
  }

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
  bool converged_ = false;
  DdpStatistics stats_;
  std::array<double, kMaxRecordedCosts> costs_{};
  int recorded_costs_ = 0;
};

}  // namespace sotvsa::vsa
