// ActuatorPlant: exact motor integration, limits, and the link equation.
#include "vsa/math/actuator_plant.hpp"
#include "vsa/math/awas_model.hpp"
#include "vsa/math/sea_model.hpp"
#include "vsa/math/vsa_problem.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace sotvsa::vsa;

TEST(IntegrateMotor, IsExactForConstantAccelerationBelowTheRateLimit) {
  double p = 0.1, v = 0.5;
  integrate_motor(p, v, 100.0, 1e-3, 6.0);
  EXPECT_NEAR(p, 0.1 + 0.5e-3 + 0.5 * 100 * 1e-6, 1e-15);
  EXPECT_NEAR(v, 0.6, 1e-15);
}

TEST(IntegrateMotor, SaturatesTheRateAtTheExactSwitchingInstant) {
  double p = 0.0, v = 5.0;
  EXPECT_TRUE(integrate_motor(p, v, 2000.0, 1e-3, 6.0));  // reaches 6 rad/s after 0.5 ms
  EXPECT_DOUBLE_EQ(v, 6.0);
  EXPECT_NEAR(p, 5.0 * 5e-4 + 0.5 * 2000 * 25e-8 + 6.0 * 5e-4, 1e-15);
}

TEST(ActuatorPlant, WithTheLinkHeldTheSpringFollowsTheMpcDoubleIntegratorExactly) {
  // Infinite link inertia = the link does not move: then x evolves as A x + B u.
  AwasModel model;
  ActuatorPlant plant(model, 1e-4, 4, LinkParameters{1e12, 0.0});
  plant.reset(0.01, 0.05);
  VsaProblem problem(model, 1e-4);
  Eigen::Vector4d x = plant.output().spring_state;
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector2d u(300.0 * std::sin(i * 0.3), 2.0 * std::cos(i * 0.2));
    x = problem.dynamics(0, x, u);
    plant.step(u, 0.0);
    EXPECT_LT((plant.output().spring_state - x).cwiseAbs().maxCoeff(), 1e-12) << "tick " << i;
  }
}

TEST(ActuatorPlant, LinkAcceleratesAsTheTorqueOverTheInertia) {
  AwasModel model;
  ActuatorPlant plant(model, 1e-4);
  plant.reset(0.02, 0.06);  // tau = 1e5 * 0.0036 * sin(0.04) = 14.4 N m
  const double tau = model.torque(0.02, 0.06);
  EXPECT_NEAR(plant.output().q_accel, tau / 0.45, 1e-9);
  // Motor 1 follows the link (theta1'' = q''): x1 stays, q' grows as tau t / I (b q' is
  // small over 10 ms: q' ~ 0.3 rad/s, b q' = 0.3 N m, 2 % of tau).
  for (int i = 0; i < 100; ++i) plant.step(Eigen::Vector2d(plant.output().q_accel, 0.0), 0.0);
  EXPECT_NEAR(plant.output().q_rate, tau * 0.01 / 0.45, 0.03 * tau * 0.01 / 0.45);
}

TEST(ActuatorPlant, ClipsAccelerationsAndStopsX2AtItsEndStop) {
  AwasModel model;
  ActuatorPlant plant(model, 1e-4);
  plant.reset(0.0, 0.0201);
  const PlantOutput& out = plant.step(Eigen::Vector2d(1e6, -1e6), 0.0);
  EXPECT_TRUE(out.motor_saturated);
  EXPECT_LE(std::abs(out.spring_state[2] + out.q_rate), model.limits().x1_rate_max + 1e-12);
  for (int i = 0; i < 100; ++i) plant.step(Eigen::Vector2d(0.0, -20.0), 0.0);
  EXPECT_GE(plant.output().spring_state[1], model.limits().x2_min);
  EXPECT_TRUE(plant.output().limit_violated);
}

TEST(ActuatorPlant, NonFiniteCommandsAreTreatedAsZero) {
  AwasModel model;
  ActuatorPlant plant(model, 1e-4);
  plant.reset(0.0, 0.06);
  plant.step(Eigen::Vector2d(std::nan(""), INFINITY), std::nan(""));
  EXPECT_TRUE(plant.output().spring_state.allFinite());
}

// The link on a linear spring (SEA, k = 300 N m/rad) with its motor held: a damped
// oscillator I q'' + b q' + k q = k theta1 + tau_ext, whose closed form is the reference.
namespace {
struct Oscillator {
  double k = 300.0, inertia = 0.45, damping = 1.0, theta1 = 0.02, tau_ext = 2.0;
  // From rest at q = 0.
  double q(double t) const {
    const double q_inf = theta1 + tau_ext / k;
    const double sigma = damping / (2.0 * inertia);
    const double wd = std::sqrt(k / inertia - sigma * sigma);
    return q_inf - q_inf * std::exp(-sigma * t) * (std::cos(wd * t) + sigma / wd * std::sin(wd * t));
  }
};

// Largest |q - q_exact| over `seconds` of ticks of dt.
double oscillator_error(const Oscillator& o, double dt, int substeps, double seconds) {
  SeaModel model;
  ActuatorPlant plant(model, dt, substeps, LinkParameters{o.inertia, o.damping});
  plant.reset(o.theta1, 0.0, 0.0);
  double worst = 0.0;
  const int ticks = static_cast<int>(std::lround(seconds / dt));
  for (int i = 1; i <= ticks; ++i) {
    plant.step(Eigen::Vector2d::Zero(), o.tau_ext);
    worst = std::max(worst, std::abs(plant.output().q - o.q(i * dt)));
  }
  return worst;
}
}  // namespace

TEST(ActuatorPlant, DampedLinkOnALinearSpringFollowsTheClosedForm) {
  // Velocity Verlet's phase error grows as t w^3 h^2 / 24: over 1 s at w = 25.8 rad/s,
  // h = 1e-4, 7e-6 rad of phase on a 0.027 rad swing, 2e-7 rad. Bound: 1e-6 rad.
  const Oscillator o;
  EXPECT_LT(oscillator_error(o, 1e-4, 1, 1.0), 1e-6);
}

TEST(ActuatorPlant, LinkIntegrationIsSecondOrder) {
  // Halving the step divides the error by 4 (a first-order scheme, such as symplectic
  // Euler with explicit damping, by 2).
  const Oscillator o;
  const double e1 = oscillator_error(o, 2e-3, 1, 1.0);
  const double e2 = oscillator_error(o, 1e-3, 1, 1.0);
  const double e3 = oscillator_error(o, 5e-4, 1, 1.0);
  EXPECT_GT(e1 / e2, 3.5) << e1 << " " << e2;
  EXPECT_LT(e1 / e2, 4.5) << e1 << " " << e2;
  EXPECT_GT(e2 / e3, 3.5) << e2 << " " << e3;
  EXPECT_LT(e2 / e3, 4.5) << e2 << " " << e3;
}

TEST(ActuatorPlant, UndampedLinkKeepsItsEnergy) {
  // Without damping or external torque, 1/2 I q'^2 + 1/2 k x1^2 is conserved; Verlet's
  // energy error stays bounded at O((w h)^2) = 7e-6 (relative) with no drift over 400
  // periods. Bound: 1e-5.
  SeaModel model;
  const double k = 300.0, inertia = 0.45;
  ActuatorPlant plant(model, 1e-4, 1, LinkParameters{inertia, 0.0});
  plant.reset(0.02, 0.0, 0.0);
  const double e0 = 0.5 * k * 0.02 * 0.02;
  double worst = 0.0;
  for (int i = 0; i < 1000000; ++i) {
    const PlantOutput& out = plant.step(Eigen::Vector2d::Zero(), 0.0);
    const double x1 = out.spring_state[0];
    const double e = 0.5 * inertia * out.q_rate * out.q_rate + 0.5 * k * x1 * x1;
    worst = std::max(worst, std::abs(e - e0) / e0);
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(ActuatorPlant, SubstepsAreFinerTicks) {
  // n sub-steps of dt / n are n ticks of dt / n under the same commands.
  AwasModel model;
  ActuatorPlant coarse(model, 4e-4, 4), fine(model, 1e-4, 1);
  coarse.reset(0.01, 0.05);
  fine.reset(0.01, 0.05);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d u(300.0 * std::sin(i * 0.3), 2.0 * std::cos(i * 0.2));
    const double tau_ext = 3.0 * std::sin(i * 0.05);
    coarse.step(u, tau_ext);
    for (int s = 0; s < 4; ++s) fine.step(u, tau_ext);
    ASSERT_NEAR(coarse.output().q, fine.output().q, 1e-13) << "tick " << i;
    ASSERT_NEAR(coarse.output().q_rate, fine.output().q_rate, 1e-11) << "tick " << i;
    ASSERT_NEAR(coarse.output().torque, fine.output().torque, 1e-10) << "tick " << i;
  }
}

TEST(ActuatorPlant, AModelParameterChangedBetweenTicksIsSeenAtTheNextTick) {
  // The step starts from the spring's last evaluation; a parameter change since must not
  // leave it stale. Two plants, one rebuilt on the new model: the same next tick.
  AwasModel model;
  ActuatorPlant plant(model, 1e-4);
  plant.reset(0.02, 0.06);
  plant.step(Eigen::Vector2d::Zero(), 0.0);
  model.set_parameter("k", 2.0 * model.parameter("k"));
  ActuatorPlant fresh(model, 1e-4);
  fresh.set_state(plant.state());
  plant.step(Eigen::Vector2d::Zero(), 0.0);
  fresh.step(Eigen::Vector2d::Zero(), 0.0);
  EXPECT_EQ(plant.output().q_rate, fresh.output().q_rate);
  EXPECT_EQ(plant.output().torque, fresh.output().torque);
}

TEST(ActuatorPlant, AnOutputTorqueMovesTheLinkAsAnExternalOneAndIsInTheMeasuredTorqueOnly) {
  // tau_out acts on the link as tau_ext does (the same motion, bit for bit), but the
  // measured torque is the spring's plus tau_out: the spring's own is unchanged.
  AwasModel model;
  ActuatorPlant at_output(model, 1e-4), on_link(model, 1e-4);
  at_output.reset(0.01, 0.06);
  on_link.reset(0.01, 0.06);
  const Eigen::Vector2d u(50.0, 0.0);
  for (int i = 0; i < 200; ++i) {
    const double d = i < 50 ? 0.0 : 4.0;
    const PlantOutput& a = at_output.step(u, 0.0, d);
    const PlantOutput& b = on_link.step(u, d);
    ASSERT_EQ(a.q, b.q);
    ASSERT_EQ(a.q_rate, b.q_rate);
    ASSERT_EQ(a.q_accel, b.q_accel);
    ASSERT_EQ(a.spring_torque, b.spring_torque);
    ASSERT_EQ(a.spring_torque, b.torque);
    ASSERT_EQ(a.torque, a.spring_torque + d);
  }
  // A non-finite output torque counts as 0.
  const PlantState before = at_output.state();
  on_link.set_state(before);
  EXPECT_EQ(at_output.step(u, 0.0, std::nan("")).torque, on_link.step(u, 0.0).torque);
}
