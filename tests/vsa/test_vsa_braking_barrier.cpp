// The braking barrier of the VSA MPC (vsa_knot.hpp, at every knot): where it starts and
// becomes infinite is the closed-form stopping point x + v^2 / (2 a) (v > 0; x - v^2 / (2 a)
// for v < 0), its gradient is the finite difference of its cost on both sides, and a link
// that outruns motor 1 (the deflection cannot stop) still leaves the MPC a feasible solve.
#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/vsa_mpc.hpp"
#include "vsa/math/vsa_problem.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

using namespace sotvsa::vsa;

namespace {

// The problem with every term but the barriers switched off, so that its cost is the
// barriers' alone (plus a control effort that does not depend on x).
VsaProblem barrier_only_problem(const ActuatorModel& model) {
  VsaProblem problem(model, 1e-4);
  VsaCostWeights w;
  w.torque = w.terminal_torque = w.torque_rate = w.nominal_x2 = 0.0;
  w.velocity.setZero();
  problem.set_weights(w);
  problem.set_bounds(problem.bounds_from_model());
  return problem;
}

// The free-zone edge of the upper stop bound of x1: the braking barrier is 0 below it.
double stop_free_max(const VsaProblem& p) { return p.bounds().stop_max[0] - p.margins().state_eps[0]; }

}  // namespace

TEST(BrakingBarrier, StartsAndBecomesInfiniteAtTheClosedFormStoppingPoint) {
  AwasModel model;
  model.set_parameter("x1_rate_max", 13.0);  // the HRP-2 joints' (hrp2.actuator_sizes)
  VsaProblem problem = barrier_only_problem(model);
  const double a = problem.braking_accel()[0];
  ASSERT_GT(a, 0.0);
  VsaProblem::KnotData d;
  const VsaProblem::Control u = VsaProblem::Control::Zero();
  const double x1_max = model.limits().x1_max;
  for (const double v : {3.0, 8.0, 11.0}) {  // inside the rate barrier's free zone (11.7)
    const double reach = v * v / (2.0 * a);
    // Positions whose stopping point is just inside the free zone, just past its edge, and
    // just short of the limit and past it: 0, positive, finite, infinite.
    const auto cost_at = [&](double stop) {
      VsaProblem::State x(stop - reach, 0.06, v, 0.0);
      return problem.running_cost(1, x, u, d) - problem.running_cost(1, VsaProblem::State(0.0, 0.06, 0.0, 0.0), u, d);
    };
    // The position itself stays inside the state barrier's free zone at these speeds.
    ASSERT_LT(stop_free_max(problem) - reach, x1_max - problem.margins().state_eps[0]);
    EXPECT_EQ(cost_at(stop_free_max(problem) - 1e-9), 0.0) << "v " << v;
    EXPECT_GT(cost_at(stop_free_max(problem) + 1e-6), 0.0) << "v " << v;
    EXPECT_TRUE(std::isfinite(cost_at(x1_max - 1e-6))) << "v " << v;
    EXPECT_FALSE(std::isfinite(cost_at(x1_max + 1e-9))) << "v " << v;
    // Moving down: the lower stop x - v^2 / (2a) against x1_min, the mirror image.
    VsaProblem::State down(model.limits().x1_min + reach + 1e-9, 0.06, -v, 0.0);
    EXPECT_TRUE(std::isfinite(problem.running_cost(1, down, u, d)));
    down[0] -= 2e-9;
    EXPECT_FALSE(std::isfinite(problem.running_cost(1, down, u, d))) << "v " << v;
    // At the terminal knot the same point.
    VsaProblem::State end(x1_max - reach + 1e-9, 0.06, v, 0.0);
    EXPECT_FALSE(std::isfinite(problem.terminal_cost(end, d))) << "v " << v;
  }
}

TEST(BrakingBarrier, GradientIsTheFiniteDifferenceOnBothSidesRunningAndTerminal) {
  AwasModel awas;
  MaccepaModel maccepa;
  awas.set_parameter("x1_rate_max", 13.0);  // the HRP-2 joints' (hrp2.actuator_sizes)
  maccepa.set_parameter("x1_rate_max", 13.0);
  for (const ActuatorModel* model : {static_cast<const ActuatorModel*>(&awas), static_cast<const ActuatorModel*>(&maccepa)}) {
    VsaProblem problem = barrier_only_problem(*model);
    const double a1 = problem.braking_accel()[0], a2 = problem.braking_accel()[1];
    const ActuatorLimits& l = model->limits();
    const double eps1 = problem.margins().state_eps[0], eps2 = problem.margins().state_eps[1];
    const double x2_mid = 0.5 * (l.x2_min + l.x2_max);
    const VsaProblem::Control u = VsaProblem::Control::Zero();
    // States whose stopping points are inside the barrier's zone, 0.4 eps from the stop
    // bound, at 0.8 of each side's free rate: x1 up, x1 down, x2 up, x2 down.
    const auto& m = problem.margins();
    struct Case { int i; double v; };
    for (const Case c : {Case{0, 0.8 * m.state_free_max[2]}, Case{0, 0.8 * m.state_free_min[2]},
                         Case{1, 0.8 * m.state_free_max[3]}, Case{1, 0.8 * m.state_free_min[3]}}) {
      VsaProblem::State x(0.0, x2_mid, 0.0, 0.0);
      const double a = c.i == 0 ? a1 : a2, eps = c.i == 0 ? eps1 : eps2;
      const double lo = c.i == 0 ? l.x1_min : l.x2_min, hi = c.i == 0 ? l.x1_max : l.x2_max;
      const double reach = c.v * c.v / (2.0 * a);
      x[c.i] = c.v > 0 ? hi - 0.4 * eps - reach : lo + 0.4 * eps + reach;
      x[2 + c.i] = c.v;
      ASSERT_GT(x[c.i], lo);
      ASSERT_LT(x[c.i], hi);
      VsaProblem::KnotData d;
      sotvsa::ocp::CostDerivatives<4, 2> running, terminal;
      problem.running_cost(1, x, u, d);
      problem.running_cost_derivatives(1, x, u, d, running);
      problem.terminal_cost(x, d);
      problem.terminal_cost_derivatives(x, d, terminal);
      for (int k = 0; k < 4; ++k) {
        const double h = (k < 2 ? 1e-7 : 1e-5) * (k % 2 == 0 ? 1.0 : 0.1);
        VsaProblem::State xp = x, xm = x;
        xp[k] += h;
        xm[k] -= h;
        VsaProblem::KnotData dp, dm;
        const double fd_run = (problem.running_cost(1, xp, u, dp) - problem.running_cost(1, xm, u, dm)) / (2 * h);
        const double fd_end = (problem.terminal_cost(xp, dp) - problem.terminal_cost(xm, dm)) / (2 * h);
        const double scale = std::max(1.0, std::abs(fd_run));
        EXPECT_NEAR(running.lx[k], fd_run, 1e-5 * scale)
            << model->name() << " coordinate " << c.i << " v " << c.v << " d/dx" << k;
        EXPECT_NEAR(terminal.lx[k], fd_end, 1e-5 * scale)
            << model->name() << " coordinate " << c.i << " v " << c.v << " d/dx" << k;
      }
      // The moving side's rate pushes the stop toward the bound: the gradient in v has
      // the sign of v (the cost grows with the speed toward the limit).
      EXPECT_GT(running.lx[2 + c.i] * c.v, 0.0) << model->name() << " coordinate " << c.i << " v " << c.v;
      // Gauss-Newton curvature of the barrier of stop(x, v) = x + v|v| / 2a: the terminal
      // block [[1, s], [s, s^2]] times b'' (rank one, s = |v| / a), the running diagonal.
      // (The rate itself is in its free zone and unweighted: lxx(v, v) is the braking
      // barrier's alone, b'' s^2, and lxx(x, v) = b'' s.)
      const double s = std::abs(c.v) / a;
      EXPECT_GT(terminal.lxx(2 + c.i, 2 + c.i), 0.0);
      EXPECT_NEAR(terminal.lxx(c.i, 2 + c.i) * s, terminal.lxx(2 + c.i, 2 + c.i), 1e-9 * terminal.lxx(2 + c.i, 2 + c.i));
      EXPECT_NEAR(running.lxx(2 + c.i, 2 + c.i), terminal.lxx(2 + c.i, 2 + c.i), 1e-9 * terminal.lxx(2 + c.i, 2 + c.i));
      EXPECT_GT(running.lxx(c.i, c.i), 0.0);
      EXPECT_EQ(running.lxx(c.i, 2 + c.i), 0.0);
    }
  }
}

// A link that moves faster than motor 1 can (q' beyond its rate limit) drives the
// deflection whatever the motor does: x1' = theta1' - q' keeps its sign, so x1 has no
// stopping point on that side. Near that side's limit a braking barrier there would make
// every plan infinite (a fault); the MPC must still solve, its motor at the limit
// following the link, the deflection held by the (relaxed) state barrier alone.
TEST(BrakingBarrier, ALinkFasterThanMotorOneLeavesAFeasibleSolve) {
  AwasModel model;
  const ActuatorLimits& l = model.limits();
  VsaMpcSettings s;
  s.weights = default_weights(model);
  VsaMpc mpc(model, s);
  VsaMpcInput in;
  const double q_rate = l.x1_rate_max + 3.0;  // the link 3 rad/s faster than the motor's limit
  // theta1' at its limit, the deflection falling at 3 rad/s, 9 mrad above x1_min: its stop
  // point (braked to x1' = 0) now 5.2 mrad above it, but 2.3 mrad below it after the
  // horizon's 2.5 ms of unavoidable fall, while x1 itself stays 1.5 mrad inside.
  in.state << l.x1_min + 0.009, 0.06, l.x1_rate_max - q_rate, 0.0;
  in.link_rate = q_rate;
  in.torque_ref = model.torque(in.state[0], in.state[1]);
  for (int tick = 0; tick < 4; ++tick) {
    const VsaMpcOutput& out = mpc.step(in);
    ASSERT_FALSE(out.fault) << "tick " << tick << ": " << describe_fault(out);
    // Its lower stop bound is off for the solve: x1 cannot stop moving down.
    EXPECT_EQ(mpc.problem().bounds().stop_min[0], -std::numeric_limits<double>::infinity());
    EXPECT_TRUE(std::isfinite(mpc.problem().bounds().stop_max[0]));
    // The plant's motor at its rate limit follows the link; the deflection keeps falling.
    in.state[0] += 1e-4 * in.state[2];
  }
  // The same state with a link the motor can follow keeps both braking bounds.
  in.link_rate = l.x1_rate_max - 1.0;
  in.state[2] = -1.0;
  mpc.reset();
  EXPECT_FALSE(mpc.step(in).fault);
  EXPECT_TRUE(std::isfinite(mpc.problem().bounds().stop_min[0]));
}
