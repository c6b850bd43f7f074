// DdpSolver on problems whose answer is known independently: a linear-quadratic problem
// (the exact Riccati/LQR solution, computed here with dense matrices) and a nonlinear
// one (monotone cost, vanishing gradient at convergence, barrier respected).
#include "vsa/math/barrier.hpp"
#include "ocp/ddp_solver.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <limits>

using namespace sotvsa::vsa;
using namespace sotvsa::ocp;

namespace {

// x+ = A x + B u (3 x 2, not a double integrator on purpose), cost
// sum_t (x^T Q x + u^T R u + 2 u^T N x + q^T x + r^T u) + x_T^T Qf x_T.
struct LqProblem {
  static constexpr int nx = 3, nu = 2, max_horizon = 20;
  static constexpr bool constant_dynamics = true;
  using State = Eigen::Matrix<double, 3, 1>;
  using Control = Eigen::Matrix<double, 2, 1>;
  using StateMatrix = Eigen::Matrix3d;
  using InputMatrix = Eigen::Matrix<double, 3, 2>;
  struct KnotData {};

  StateMatrix A, Q, Qf;
  InputMatrix B;
  Eigen::Matrix2d R;
  Eigen::Matrix<double, 2, 3> N;
  State q;
  Control r;

  LqProblem() {
    A << 1.0, 0.1, 0.0, -0.2, 0.9, 0.1, 0.05, 0.0, 1.02;
    B << 0.0, 0.1, 0.1, 0.0, 0.05, 0.2;
    Q << 2.0, 0.3, 0.0, 0.3, 1.0, 0.1, 0.0, 0.1, 0.5;
    Qf = 5.0 * Q;
    R << 0.4, 0.05, 0.05, 0.2;
    N << 0.1, 0.0, 0.05, 0.0, -0.05, 0.02;
    q << 0.3, -0.1, 0.2;
    r << 0.05, -0.02;
  }
  State dynamics(int, const State& x, const Control& u) const { return A * x + B * u; }
  void dynamics_derivatives(int, const State&, const Control&, StateMatrix& fx, InputMatrix& fu) const {
    fx = A;
    fu = B;
  }
  double running_cost(int, const State& x, const Control& u, KnotData&) const {
    return x.dot(Q * x) + u.dot(R * u) + 2 * u.dot(N * x) + q.dot(x) + r.dot(u);
  }
  void running_cost_derivatives(int, const State& x, const Control& u, const KnotData&,
                                CostDerivatives<3, 2>& d) const {
    d.lx = 2 * Q * x + 2 * N.transpose() * u + q;
    d.lu = 2 * R * u + 2 * N * x + r;
    d.lxx = 2 * Q;
    d.luu = 2 * R;
    d.lux = 2 * N;
  }
  double terminal_cost(const State& x, KnotData&) const { return x.dot(Qf * x); }
  void terminal_cost_derivatives(const State& x, const KnotData&, CostDerivatives<3, 2>& d) const {
    d.lx = 2 * Qf * x;
    d.lxx = 2 * Qf;
  }
};

// The same problem solved as one dense quadratic program in U = (u_0 .. u_{T-1}):
// X = Phi x0 + Gamma U, J(U) quadratic, U* = -H^-1 g. Independent of any recursion.
Eigen::VectorXd dense_optimum(const LqProblem& p, const Eigen::Vector3d& x0, int T) {
  const int n = 3, m = 2;
  Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(n * (T + 1), n);
  Eigen::MatrixXd gamma = Eigen::MatrixXd::Zero(n * (T + 1), m * T);
  Eigen::Matrix3d power = Eigen::Matrix3d::Identity();
  for (int t = 0; t <= T; ++t) {
    phi.block(n * t, 0, n, n) = power;
    power = p.A * power;
  }
  for (int t = 1; t <= T; ++t) {
    for (int s = 0; s < t; ++s) {
      Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
      for (int i = 0; i < t - 1 - s; ++i) a = p.A * a;
      gamma.block(n * t, m * s, n, m) = a * p.B;
    }
  }
  // J = sum x_t^T Qbar x_t + U^T Rbar U + 2 U^T Nbar X + qbar^T X + rbar^T U
  Eigen::MatrixXd qbar = Eigen::MatrixXd::Zero(n * (T + 1), n * (T + 1));
  Eigen::MatrixXd nbar = Eigen::MatrixXd::Zero(m * T, n * (T + 1));
  Eigen::MatrixXd rbar = Eigen::MatrixXd::Zero(m * T, m * T);
  Eigen::VectorXd qlin = Eigen::VectorXd::Zero(n * (T + 1));
  Eigen::VectorXd rlin = Eigen::VectorXd::Zero(m * T);
  for (int t = 0; t < T; ++t) {
    qbar.block(n * t, n * t, n, n) = p.Q;
    rbar.block(m * t, m * t, m, m) = p.R;
    nbar.block(m * t, n * t, m, n) = p.N;
    qlin.segment(n * t, n) = p.q;
    rlin.segment(m * t, m) = p.r;
  }
  qbar.block(n * T, n * T, n, n) = p.Qf;
  const Eigen::MatrixXd H = 2 * (gamma.transpose() * qbar * gamma + rbar + nbar * gamma + gamma.transpose() * nbar.transpose());
  const Eigen::VectorXd g = 2 * gamma.transpose() * qbar * phi * x0 + 2 * nbar * phi * x0 +
                            gamma.transpose() * qlin + rlin;
  return -H.ldlt().solve(g);
}

// The solver's controls from x0 are the dense optimum's, to 1e-9.
template <class Solver>
void expect_dense_optimum(const Solver& solver, const LqProblem& problem, const Eigen::Vector3d& x0, int T) {
  const Eigen::VectorXd expected = dense_optimum(problem, x0, T);
  for (int t = 0; t < T; ++t) {
    EXPECT_NEAR(solver.control(t)[0], expected[2 * t], 1e-9) << "t=" << t;
    EXPECT_NEAR(solver.control(t)[1], expected[2 * t + 1], 1e-9) << "t=" << t;
  }
}

// Textbook finite-horizon Riccati recursion for the feedback gains (no offsets).
std::vector<Eigen::Matrix<double, 2, 3>> riccati_gains(const LqProblem& p, int T) {
  std::vector<Eigen::Matrix<double, 2, 3>> gains(T);
  Eigen::Matrix3d P = p.Qf;
  for (int t = T - 1; t >= 0; --t) {
    const Eigen::Matrix2d S = p.R + p.B.transpose() * P * p.B;
    const Eigen::Matrix<double, 2, 3> M = p.N + p.B.transpose() * P * p.A;
    gains[t] = -S.inverse() * M;
    P = p.Q + p.A.transpose() * P * p.A - M.transpose() * S.inverse() * M;
  }
  return gains;
}

}  // namespace

TEST(DdpSolver, OnALinearQuadraticProblemEqualsTheDenseOptimumInOneIteration) {
  LqProblem problem;
  const int T = 15;
  DdpSolver<LqProblem> solver(problem, T);
  const Eigen::Vector3d x0(1.0, -0.5, 0.3);
  solver.set_controls(Eigen::Vector2d(0.7, -0.4));  // any guess: one Newton step is exact
  const DdpStatistics& stats = solver.solve(x0);
  ASSERT_EQ(stats.status, DdpStatus::kConverged);
  EXPECT_LE(stats.iterations, 2);  // one step, one backward pass to see it is done
  expect_dense_optimum(solver, problem, x0, T);
}

TEST(DdpSolver, FeedbackGainsAreTheRiccatiGains) {
  LqProblem problem;
  const int T = 15;
  DdpSolver<LqProblem> solver(problem, T);
  solver.solve(Eigen::Vector3d(0.2, 0.1, -0.3));
  const auto gains = riccati_gains(problem, T);
  for (int t = 0; t < T; ++t) {
    EXPECT_LT((solver.feedback_gain(t) - gains[t]).cwiseAbs().maxCoeff(), 1e-9) << "t=" << t;
  }
}

namespace {

// A pendulum-like nonlinear problem with a barrier on its velocity:
// x = (angle, rate), x+ = (a + h w, w + h (u - 10 sin a)), cost (cos-shaped tracking) +
// control effort + barrier |w| < 2.
struct NonlinearProblem {
  static constexpr int nx = 2, nu = 1, max_horizon = 40;
  static constexpr bool constant_dynamics = false;
  using State = Eigen::Vector2d;
  using Control = Eigen::Matrix<double, 1, 1>;
  using StateMatrix = Eigen::Matrix2d;
  using InputMatrix = Eigen::Matrix<double, 2, 1>;
  struct KnotData {};
  double h = 0.05, target = 2.0, w_max = 2.0, eps = 0.5;

  State dynamics(int, const State& x, const Control& u) const {
    return State(x[0] + h * x[1], x[1] + h * (u[0] - 10 * std::sin(x[0])));
  }
  void dynamics_derivatives(int, const State& x, const Control&, StateMatrix& fx, InputMatrix& fu) const {
    fx << 1, h, -10 * h * std::cos(x[0]), 1;
    fu << 0, h;
  }
  double state_cost(const State& x) const {
    const double b = box_barrier(x[1], -w_max, w_max, eps).value;
    return 1 - std::cos(x[0] - target) + 0.01 * x[1] * x[1] + b;
  }
  double running_cost(int, const State& x, const Control& u, KnotData&) const {
    return state_cost(x) + 1e-3 * u[0] * u[0];
  }
  void state_derivatives(const State& x, CostDerivatives<2, 1>& d) const {
    const BarrierValue b = box_barrier(x[1], -w_max, w_max, eps);
    d.lx << std::sin(x[0] - target), 0.02 * x[1] + b.first;
    // Gauss-Newton-like PSD Hessian: the cosine's curvature clipped at 0.
    d.lxx << std::max(0.0, std::cos(x[0] - target)), 0, 0, 0.02 + b.second;
  }
  void running_cost_derivatives(int, const State& x, const Control& u, const KnotData&,
                                CostDerivatives<2, 1>& d) const {
    state_derivatives(x, d);
    d.lu << 2e-3 * u[0];
    d.luu << 2e-3;
    d.lux.setZero();
  }
  double terminal_cost(const State& x, KnotData&) const { return 10 * state_cost(x); }
  void terminal_cost_derivatives(const State& x, const KnotData&, CostDerivatives<2, 1>& d) const {
    state_derivatives(x, d);
    d.lx *= 10;
    d.lxx *= 10;
  }
};

double total_cost(const NonlinearProblem& p, const Eigen::Vector2d& x0, const std::vector<double>& us) {
  NonlinearProblem::KnotData d;
  Eigen::Vector2d x = x0;
  double c = 0;
  for (double u : us) {
    const Eigen::Matrix<double, 1, 1> uu(u);
    c += p.running_cost(0, x, uu, d);
    x = p.dynamics(0, x, uu);
  }
  return c + p.terminal_cost(x, d);
}

}  // namespace

TEST(DdpSolver, OnANonlinearProblemTheCostDecreasesMonotonically) {
  NonlinearProblem problem;
  DdpSolver<NonlinearProblem> solver(problem, 40);
  solver.settings().max_iterations = 200;
  const DdpStatistics& stats = solver.solve(Eigen::Vector2d(0.0, 0.0));
  ASSERT_EQ(stats.status, DdpStatus::kConverged);
  ASSERT_GE(solver.recorded_costs(), 3);  // it had to iterate: a real nonlinear solve
  for (int i = 1; i < solver.recorded_costs(); ++i) {
    EXPECT_LT(solver.recorded_cost(i), solver.recorded_cost(i - 1)) << "iteration " << i;
  }
}

TEST(DdpSolver, AtConvergenceTheGradientOfTheCostVanishes) {
  NonlinearProblem problem;
  DdpSolver<NonlinearProblem> solver(problem, 40);
  solver.settings().max_iterations = 200;
  solver.settings().expected_decrease_tolerance = 1e-14;
  const Eigen::Vector2d x0(0.0, 0.0);
  ASSERT_EQ(solver.solve(x0).status, DdpStatus::kConverged);
  std::vector<double> us(40);
  for (int t = 0; t < 40; ++t) us[t] = solver.control(t)[0];
  // Central differences of the true total cost, independently of the solver's own model.
  double worst = 0, scale = 0;
  for (int t = 0; t < 40; ++t) {
    std::vector<double> p = us, m = us;
    const double h = 1e-6;
    p[t] += h;
    m[t] -= h;
    worst = std::max(worst, std::abs((total_cost(problem, x0, p) - total_cost(problem, x0, m)) / (2 * h)));
    // Gradient scale at the initial guess, to make "vanishes" relative.
    std::vector<double> z(40, 0.0), zp = z;
    zp[t] += h;
    scale = std::max(scale, std::abs((total_cost(problem, x0, zp) - total_cost(problem, x0, z)) / h));
  }
  EXPECT_LT(worst, 1e-5 * scale) << "gradient " << worst << " vs initial " << scale;
}

TEST(DdpSolver, TheBarrierIsNeverCrossedAlongTheIterates) {
  NonlinearProblem problem;
  problem.target = 3.0;  // far: the unconstrained optimum would swing faster than w_max
  DdpSolver<NonlinearProblem> solver(problem, 40);
  solver.settings().max_iterations = 200;
  double fastest = 0.0;
  for (int iterations = 1; iterations <= 60; iterations += 7) {
    solver.set_controls(Eigen::Matrix<double, 1, 1>(0.0));
    solver.settings().max_iterations = iterations;
    const DdpStatistics& stats = solver.solve(Eigen::Vector2d(0.0, 0.0));
    ASSERT_TRUE(stats.usable());
    for (int t = 0; t <= 40; ++t) {
      EXPECT_LT(std::abs(solver.state(t)[1]), problem.w_max);
      fastest = std::max(fastest, std::abs(solver.state(t)[1]));
    }
  }
  // The test means something only if the solution pressed into the barrier's margin.
  EXPECT_GT(fastest, problem.w_max - problem.eps);
}

TEST(DdpSolver, ANanInitialStateIsReportedNotPropagated) {
  NonlinearProblem problem;
  DdpSolver<NonlinearProblem> solver(problem, 10);
  const DdpStatistics& stats = solver.solve(Eigen::Vector2d(std::nan(""), 0.0));
  EXPECT_EQ(stats.status, DdpStatus::kNonFinite);
  EXPECT_FALSE(stats.usable());
}

// The VSA problem takes the solver's scalar 4 x 2 double-integrator backward pass; it
// must give the same gains as the generic Eigen-block pass (and so as the dense one,
// which the LQR tests check).
#include "vsa/math/awas_model.hpp"
#include "vsa/math/vsa_problem.hpp"

namespace {
// An AwAS problem whose barrier and costs are all active (the passes' comparisons).
VsaProblem pass_test_problem(const AwasModel& model) {
  VsaProblem problem(model, 1e-4);
  VsaCostWeights w;
  w.velocity << 0.01, 0.1;
  w.torque_rate = 1e-7;
  w.nominal_x2 = 100.0;
  problem.set_weights(w);
  problem.set_reference(12.0, 0.0, 500.0, 25);
  return problem;
}
}  // namespace

TEST(DdpSolver, ScalarDoubleIntegratorPassEqualsTheGenericPass) {
  AwasModel model;
  const VsaProblem problem = pass_test_problem(model);
  VsaDdpSolver fast(problem, 25), generic(problem, 25);
  generic.set_generic_backward_pass(true);
  for (auto* s : {&fast, &generic}) {
    s->settings().max_iterations = 1;
    s->set_controls(Eigen::Vector2d(100.0, 1.0));
  }
  const Eigen::Vector4d x0(0.01, 0.05, 0.3, 0.01);
  fast.solve(x0);
  generic.solve(x0);
  for (int t = 0; t < 25; ++t) {
    const double scale = generic.feedback_gain(t).cwiseAbs().maxCoeff();
    EXPECT_LT((fast.feedback_gain(t) - generic.feedback_gain(t)).cwiseAbs().maxCoeff(), 1e-10 * scale) << t;
    EXPECT_LT((fast.feedforward(t) - generic.feedforward(t)).cwiseAbs().maxCoeff(),
              1e-10 * (generic.feedforward(t).cwiseAbs().maxCoeff() + 1e-12)) << t;
  }
  EXPECT_NEAR(fast.statistics().expected_decrease, generic.statistics().expected_decrease,
              1e-10 * std::abs(generic.statistics().expected_decrease));
}

// With Levenberg-Marquardt regularisation the double-integrator pass takes its gains from
// Quu + mu I and its value from the unregularised Quu (as the generic pass does, after
// Tassa, Erez, Todorov 2012): the same gains at every knot (the value update is what
// carries one knot's gains into the earlier ones) and the same expected decrease.
TEST(DdpSolver, RegularisedDoubleIntegratorPassEqualsTheGenericPass) {
  AwasModel model;
  const VsaProblem problem = pass_test_problem(model);
  const Eigen::Vector4d x0(0.01, 0.05, 0.3, 0.01);
  for (const double mu : {1e-6, 1e-2, 10.0, 1e4}) {
    VsaDdpSolver fast(problem, 25), generic(problem, 25);
    generic.set_generic_backward_pass(true);
    for (auto* s : {&fast, &generic}) {
      s->set_controls(Eigen::Vector2d(100.0, 1.0));
      ASSERT_TRUE(s->start_solve(x0));
      s->set_regularisation(mu);
      s->iterate();
    }
    double gain_change = 0.0;  // how far mu moved the gains from the plain pass's
    VsaDdpSolver plain(problem, 25);
    plain.set_controls(Eigen::Vector2d(100.0, 1.0));
    ASSERT_TRUE(plain.start_solve(x0));
    plain.iterate();
    for (int t = 0; t < 25; ++t) {
      const double scale = generic.feedback_gain(t).cwiseAbs().maxCoeff();
      EXPECT_LT((fast.feedback_gain(t) - generic.feedback_gain(t)).cwiseAbs().maxCoeff(), 1e-10 * scale)
          << "mu " << mu << ", knot " << t;
      EXPECT_LT((fast.feedforward(t) - generic.feedforward(t)).cwiseAbs().maxCoeff(),
                1e-10 * (generic.feedforward(t).cwiseAbs().maxCoeff() + 1e-12))
          << "mu " << mu << ", knot " << t;
      gain_change = std::max(gain_change, (plain.feedback_gain(t) - generic.feedback_gain(t)).cwiseAbs().maxCoeff() /
                                              plain.feedback_gain(t).cwiseAbs().maxCoeff());
    }
    EXPECT_NEAR(fast.statistics().expected_decrease, generic.statistics().expected_decrease,
                1e-10 * std::abs(generic.statistics().expected_decrease)) << "mu " << mu;
    // The comparison means something only where mu changed the gains.
    if (mu >= 10.0) {
      EXPECT_GT(gain_change, 1e-3) << "mu " << mu;
    }
  }
}

// Warm start from the shifted plan (the MPC's tick): the first step is taken at the
// previous solution, shifted, from a new x0 that it did not start from.
namespace {

// The LQ problem with the costs "from knot data" that let the solver predict the first
// step's cost (its knot data are empty: the cost is a closed form).
struct LqProblemWithPrediction : LqProblem {
  double running_cost_from_data(int t, const State& x, const Control& u, const KnotData&) const {
    KnotData d;
    return running_cost(t, x, u, d);
  }
  double terminal_cost_from_data(const State& x, const KnotData&) const {
    KnotData d;
    return terminal_cost(x, d);
  }
};

}  // namespace

TEST(DdpSolver, FromAShiftedPlanOneStepIsExactOnALinearQuadraticProblem) {
  LqProblemWithPrediction problem;
  const int T = 15;
  DdpSolver<LqProblemWithPrediction> solver(problem, T);
  solver.settings().model_agreement_tolerance = 0.05;  // as the MPC sets it
  ASSERT_EQ(solver.solve(Eigen::Vector3d(1.0, -0.5, 0.3)).status, DdpStatus::kConverged);
  solver.shift();
  // Not where the shifted plan starts: a defect of about 0.2 in each coordinate.
  const Eigen::Vector3d x0(0.4, 0.3, -0.2);
  const DdpStatistics& stats = solver.solve(x0);
  ASSERT_EQ(stats.status, DdpStatus::kConverged);
  EXPECT_TRUE(stats.from_shifted);
  // The quadratic model is the problem: its prediction, defect included, is the cost.
  EXPECT_NEAR(stats.predicted_cost, stats.cost, 1e-10 * std::abs(stats.cost));
  // So the full step lands on the optimum and is recognised as converged at once.
  EXPECT_EQ(stats.iterations, 1);
  expect_dense_optimum(solver, problem, x0, T);
}

TEST(DdpSolver, FromAShiftedPlanANonlinearSolveReachesTheSameOptimumAsAFreshOne) {
  NonlinearProblem problem;
  const int T = 40;
  DdpSolver<NonlinearProblem> warm(problem, T), fresh(problem, T);
  for (auto* s : {&warm, &fresh}) {
    s->settings().max_iterations = 200;
    s->settings().expected_decrease_tolerance = 1e-13;
  }
  ASSERT_EQ(warm.solve(Eigen::Vector2d(0.0, 0.0)).status, DdpStatus::kConverged);
  warm.shift();
  const Eigen::Vector2d x0 = warm.state(0) + Eigen::Vector2d(0.05, -0.1);  // a disturbance
  const DdpStatistics& ws = warm.solve(x0);
  ASSERT_EQ(ws.status, DdpStatus::kConverged);
  EXPECT_TRUE(ws.from_shifted);
  // No prediction without the *_from_data costs; the iterations after the first step
  // are the usual ones, so the costs they record still decrease monotonically.
  EXPECT_TRUE(std::isnan(ws.predicted_cost));
  for (int i = 1; i < warm.recorded_costs(); ++i) EXPECT_LT(warm.recorded_cost(i), warm.recorded_cost(i - 1));
  fresh.set_controls(Eigen::Matrix<double, 1, 1>(0.0));
  ASSERT_EQ(fresh.solve(x0).status, DdpStatus::kConverged);
  EXPECT_FALSE(fresh.statistics().from_shifted);
  EXPECT_NEAR(ws.cost, fresh.statistics().cost, 1e-8 * fresh.statistics().cost);
  for (int t = 0; t < T; ++t) EXPECT_NEAR(warm.control(t)[0], fresh.control(t)[0], 1e-3) << "t=" << t;
}

TEST(DdpSolver, AShiftedPlanIsNotUsedAfterANewGuessOrWhenSwitchedOff) {
  LqProblemWithPrediction problem;
  DdpSolver<LqProblemWithPrediction> solver(problem, 10);
  solver.solve(Eigen::Vector3d(1.0, 0.0, 0.0));
  solver.shift();
  solver.set_controls(Eigen::Vector2d::Zero());  // the caller's guess replaces the plan
  EXPECT_FALSE(solver.solve(Eigen::Vector3d(0.5, 0.0, 0.0)).from_shifted);
  solver.shift();
  solver.settings().linearise_at_shifted_trajectory = false;
  EXPECT_FALSE(solver.solve(Eigen::Vector3d(0.5, 0.1, 0.0)).from_shifted);
  solver.settings().linearise_at_shifted_trajectory = true;
  solver.shift();
  EXPECT_TRUE(solver.solve(Eigen::Vector3d(0.5, 0.1, 0.0)).from_shifted);
}
