// The capture-point CoM law (sot/math/capture_point_law.hpp) against closed forms: near
// rest it is the PD kp = k omega, kd = omega + k; on the linear inverted pendulum it makes
// the capture point converge as e^{-k t} (the loop integrated numerically); a CoP the feet
// cannot give is clamped onto the support's edge, and the acceleration is the one that CoP
// gives.
#include "sot/math/capture_point_law.hpp"

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace sotvsa::sot {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

CapturePointLaw wide_law(double omega, double gain) {
  CapturePointLaw law;
  law.omega = omega;
  law.gain = gain;
  law.support_min = Vector2d::Constant(-1e3);  // never reached
  law.support_max = Vector2d::Constant(1e3);
  return law;
}

TEST(CapturePointLaw, InsideTheSupportItIsThePdOfGainsKOmegaAndOmegaPlusK) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 100; ++k) {
    const CapturePointLaw law = wide_law(3.0 + u(rng), 10.0 + 5 * u(rng));
    const Vector3d c(0.1 * u(rng), 0.1 * u(rng), 0.8 + 0.05 * u(rng)), v(u(rng), u(rng), u(rng)),
        c_ref(0.1 * u(rng), 0.1 * u(rng), 0.8);
    CapturePointCommand out;
    capture_point_com_acceleration(law, c, v, c_ref, out);
    const double w = law.omega, g = law.gain;
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(out.ddc(i), -g * w * (c(i) - c_ref(i)) - (w + g) * v(i), 1e-12);
      EXPECT_NEAR(out.capture_point(i), c(i) + v(i) / w, 1e-15);
    }
    EXPECT_NEAR(out.ddc(2), law.kp_z * (c_ref(2) - c(2)) - law.kd_z * v(2), 1e-12);
    EXPECT_FALSE(out.saturated);
  }
}

TEST(CapturePointLaw, OnThePendulumTheCapturePointConvergesAtRateK) {
  // c'' = the law's acceleration (the pendulum's CoP is then the law's), integrated by RK4
  const double w = 3.465, k = 10.0;
  const CapturePointLaw law = wide_law(w, k);
  const Vector3d c_ref(0.02, -0.01, 0.8);
  Vector2d c(0.05, 0.03), v(0.3, -0.2);
  const Vector2d xi0 = c + v / w;
  const auto accel = [&](const Vector2d& x, const Vector2d& xd) {
    CapturePointCommand out;
    capture_point_com_acceleration(law, Vector3d(x(0), x(1), 0.8), Vector3d(xd(0), xd(1), 0), c_ref, out);
    return Vector2d(out.ddc.head<2>());
  };
  const double h = 1e-4;
  for (int n = 1; n <= 5000; ++n) {
    const Vector2d a1 = accel(c, v), v1 = v;
    const Vector2d a2 = accel(c + 0.5 * h * v1, v + 0.5 * h * a1), v2 = v + 0.5 * h * a1;
    const Vector2d a3 = accel(c + 0.5 * h * v2, v + 0.5 * h * a2), v3 = v + 0.5 * h * a2;
    const Vector2d a4 = accel(c + h * v3, v + h * a3), v4 = v + h * a3;
    c += h / 6 * (v1 + 2 * v2 + 2 * v3 + v4);
    v += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
    if (n % 1000 == 0) {
      const double t = n * h;
      const Vector2d A = xi0 - c_ref.head<2>();
      const Vector2d expected = c_ref.head<2>() + A * std::exp(-k * t);
      EXPECT_LT((c + v / w - expected).norm(), 1e-9) << "t " << t;
      // and the CoM follows it home, c' = omega (xi - c): c = xi_ref + B e^{-kt} + (c0 - xi_ref - B) e^{-omega t}
      const Vector2d B = w / (w - k) * A;
      const Vector2d c_expected = c_ref.head<2>() + B * std::exp(-k * t) +
                                  (Vector2d(0.05, 0.03) - c_ref.head<2>() - B) * std::exp(-w * t);
      EXPECT_LT((c - c_expected).norm(), 1e-9) << "t " << t;
    }
  }
}

TEST(CapturePointLaw, ACopOutsideTheSupportIsClampedOntoItsEdge) {
  CapturePointLaw law;
  law.omega = 3.5;
  law.gain = 10;
  law.support_min = Vector2d(-0.07, -0.10);
  law.support_max = Vector2d(0.12, 0.10);
  const Vector3d c_ref(0.02, 0.0, 0.8), c(0.02, 0.01, 0.8), v(0.0, 0.3, 0.0);  // pushed along +y
  CapturePointCommand out;
  capture_point_com_acceleration(law, c, v, c_ref, out);
  const double xi = 0.01 + 0.3 / 3.5, p_star = xi + 10 / 3.5 * xi;
  ASSERT_GT(p_star, 0.10);
  EXPECT_TRUE(out.saturated);
  EXPECT_EQ(out.cop(1), 0.10);
  EXPECT_NEAR(out.ddc(1), 3.5 * 3.5 * (0.01 - 0.10), 1e-12);  // the acceleration that CoP gives
  EXPECT_NEAR(out.cop(0), 0.02, 1e-15);                        // x at rest: inside, untouched
  EXPECT_NEAR(out.ddc(0), 0.0, 1e-15);
  // the other way, onto the lower edge
  capture_point_com_acceleration(law, c, -v, c_ref, out);
  EXPECT_EQ(out.cop(1), -0.10);
  EXPECT_NEAR(out.ddc(1), 3.5 * 3.5 * (0.01 + 0.10), 1e-12);
}

TEST(CapturePointLaw, WithAnAngularMomentumRateTheGroundWrenchHasItsCopWhereTheLawPutsIt) {
  // Newton-Euler on the whole robot: the ground force f = m (c'' + g) at the CoP p (on the
  // ground, the pendulum's height below the CoM) has the moment (p - c) x f about the CoM,
  // which must be the angular momentum's rate asked; the law's CoP must be that p.
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 100; ++k) {
    CapturePointLaw law;
    law.omega = 3.465;
    law.gain = 10;
    law.mass = 58;
    law.support_min = Vector2d(-0.07, -0.09);
    law.support_max = Vector2d(0.12, 0.09);
    const double z = law.gravity / (law.omega * law.omega);
    const Vector3d c_ref(0.02, 0.0, z), c(0.02 + 0.02 * u(rng), 0.02 * u(rng), z), v(0.3 * u(rng), 0.3 * u(rng), 0),
        L_dot(20 * u(rng), 20 * u(rng), 5 * u(rng));
    CapturePointCommand out;
    capture_point_com_acceleration(law, c, v, c_ref, out, L_dot);
    ASSERT_NEAR(out.ddc(2), 0.0, 1e-12);  // at its height, at rest vertically: f_z = m g
    const Vector3d f = law.mass * (out.ddc + Vector3d(0, 0, law.gravity));
    const Vector3d p(out.cop(0), out.cop(1), c(2) - z);
    const Vector3d moment = (p - c).cross(f);
    EXPECT_NEAR(moment(0), L_dot(0), 1e-9 * (1 + L_dot.norm()));
    EXPECT_NEAR(moment(1), L_dot(1), 1e-9 * (1 + L_dot.norm()));
  }
}

TEST(CapturePointLaw, BadParametersAreNamed) {
  CapturePointLaw law;
  EXPECT_NO_THROW(law.validate());
  law.support_min(1) = 0.2;  // above support_max
  try {
    law.validate();
    ADD_FAILURE() << "an empty box was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("along y"), std::string::npos) << e.what();
  }
  law = CapturePointLaw{};
  law.gain = 0;
  EXPECT_THROW(law.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace sotvsa::sot
