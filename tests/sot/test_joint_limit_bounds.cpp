// JointLimitBounds (math/joint_limit_bounds.hpp) against the exact discrete dynamics it
// promises to keep: a joint that takes any acceleration inside its bounds, held for dt,
// never leaves its limits; the upper bound is the largest acceleration whose next state
// can still stop at the limit with a_max (checked on the definition, not the formula);
// and a state that can no longer be kept inside is told to brake as hard as it can.
#include "sot/math/joint_limit_bounds.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace {

using sotvsa::sot::acceleration_toward_limit;
using sotvsa::sot::JointLimitBounds;

// One step of the stage: the acceleration held for dt (exact for a double integrator).
void step(double& q, double& v, double a, double dt) {
  q += v * dt + 0.5 * a * dt * dt;
  v += a * dt;
}

// Whether (d ahead, speed s toward the limit) can stop before the limit braking a_max.
bool viable(double d, double s, double a_max) { return d >= 0 && (s <= 0 || s * s <= 2 * a_max * d * (1 + 1e-12)); }

JointLimitBounds one_joint(double lo, double hi, double a_max, double dt) {
  JointLimitBounds b;
  b.q_min = Eigen::VectorXd::Constant(1, lo);
  b.q_max = Eigen::VectorXd::Constant(1, hi);
  b.a_max = Eigen::VectorXd::Constant(1, a_max);
  b.dt = dt;
  return b;
}

TEST(JointLimitBounds, AnyAccelerationInsideTheBoundsKeepsTheJointInsideItsLimits) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int pressed = 0;  // steps that took an acceleration within 1 % of a bound near a limit
  for (int trial = 0; trial < 400; ++trial) {
    const double lo = -0.5 - u(rng), hi = 0.2 + u(rng), a_max = 5 + 50 * u(rng), dt = trial % 2 ? 1e-3 : 5e-3;
    const JointLimitBounds b = one_joint(lo, hi, a_max, dt);
    // a viable start: inside, and able to stop before either limit
    double q = lo + (hi - lo) * u(rng);
    const double v_max = std::sqrt(2 * a_max * std::min(hi - q, q - lo));
    double v = v_max * (2 * u(rng) - 1);
    Eigen::VectorXd lower(1), upper(1);
    for (int k = 0; k < 3000; ++k) {
      b.compute(Eigen::VectorXd::Constant(1, q), Eigen::VectorXd::Constant(1, v), lower, upper);
      ASSERT_LE(lower[0], upper[0] + 1e-9) << "trial " << trial << " step " << k;
      ASSERT_GE(upper[0], -a_max - 1e-12);  // the joint can always do what it is asked
      ASSERT_LE(lower[0], a_max + 1e-12);
      // mostly at a bound (the most aggressive choice), sometimes anywhere between
      const double pick = k % 7 == 0 ? u(rng) : (k / 50) % 2 ? 1.0 : 0.0;
      const double a = std::clamp(lower[0] + pick * (upper[0] - lower[0]), -a_max, a_max);
      pressed += (std::min(hi - q, q - lo) < 1e-2 && (pick == 0.0 || pick == 1.0));
      step(q, v, a, dt);
      ASSERT_LE(q, hi + 1e-12) << "trial " << trial << " step " << k;
      ASSERT_GE(q, lo - 1e-12) << "trial " << trial << " step " << k;
    }
  }
  EXPECT_GT(pressed, 10000);  // the test means something only if the joints were driven at their limits
}

// The bound is the largest acceleration whose next state is inside the limit and viable.
TEST(JointLimitBounds, TheUpperBoundIsTheLargestAccelerationWithAViableNextState) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int bound_by_viability = 0, bound_by_position = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const double a_max = 5 + 50 * u(rng), dt = 1e-3 * (1 + 9 * u(rng));
    double d = 0.3 * u(rng) * u(rng);
    double s = std::sqrt(2 * a_max * d) * (2 * u(rng) - 1.2);  // toward (viable) or away
    if (trial % 2) {  // slow and close (s < a dt, d < s dt / 2): it must turn back within the period
      s = a_max * dt * u(rng);
      d = s * s / (2 * a_max) + (s * dt / 2 - s * s / (2 * a_max)) * u(rng);
    }
    const double x = acceleration_toward_limit(d, s, a_max, dt);
    if (x <= -a_max) continue;  // clamped: the definition's maximum is below what it can brake
    auto next_ok = [&](double a) {
      const double d1 = d - s * dt - 0.5 * a * dt * dt, s1 = s + a * dt;
      return viable(d1, s1, a_max);
    };
    const double h = 1e-6 * (std::abs(x) + a_max);
    EXPECT_TRUE(next_ok(x - h)) << "trial " << trial;
    EXPECT_FALSE(next_ok(x + h)) << "trial " << trial << ": a larger acceleration is still safe: d " << d << " s " << s
                                 << " x " << x << " a_max " << a_max << " dt " << dt << " s1 " << s + x * dt << " d1 "
                                 << d - s * dt - 0.5 * x * dt * dt;
    (s + x * dt <= 0 ? bound_by_position : bound_by_viability)++;
  }
  EXPECT_GT(bound_by_viability, 100);
  EXPECT_GT(bound_by_position, 10);
}

TEST(JointLimitBounds, PastViabilityTheBoundBrakesAsHardAsItCan) {
  const double a_max = 10, dt = 1e-3;
  // 1 cm from the limit at 1 m/s: stopping needs 50 m/s^2
  EXPECT_EQ(acceleration_toward_limit(0.01, 1.0, a_max, dt), -a_max);
  // at rest far away: the bound is loose (no limit in sight within a period)
  EXPECT_GT(acceleration_toward_limit(1.0, 0.0, a_max, dt), 1e3);
  // no limit at all
  EXPECT_TRUE(std::isinf(acceleration_toward_limit(INFINITY, 3.0, a_max, dt)));
  // past the limit (q > q_max): no further
  const JointLimitBounds b = one_joint(-1, 0.5, a_max, dt);
  Eigen::VectorXd lower(1), upper(1);
  b.compute(Eigen::VectorXd::Constant(1, 0.6), Eigen::VectorXd::Constant(1, 0.0), lower, upper);
  EXPECT_LE(upper[0], 0.0);
  EXPECT_LE(lower[0], upper[0]);
}

}  // namespace
