// ActuatorPlant: exact motor integration, limits, and the link equation.
#include "vsa/math/actuator_plant.hpp"
#include "vsa/math/awas_model.hpp"
#include "vsa/math/vsa_problem.hpp"

#include <gtest/gtest.h>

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
