// The linear inverted pendulum's push bound (sot/math/linear_inverted_pendulum.hpp) against
// a numerical integration of the pendulum itself: c'' = omega^2 (c - p) + F / m, RK4,
// the CoP held at the support's edge from the push's onset. The reference asks the
// dynamics only (does the CoM, after the push, fall back inside or over the edge?), not the
// capture point the closed form is built on.
#include "sot/math/linear_inverted_pendulum.hpp"

#include "message_of.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace sotvsa::sot {
namespace {

struct State {
  double c, v;
};

// c'' = omega^2 (c - p) + F / m by RK4 for `seconds` (the CoP p and the force constant).
State integrate(State s, double omega, double p, double accel, double seconds, double h = 1e-4) {
  const auto f = [&](const State& x) { return State{x.v, omega * omega * (x.c - p) + accel}; };
  const int n = static_cast<int>(std::ceil(seconds / h));
  const double dt = seconds / n;
  for (int i = 0; i < n; ++i) {
    const State k1 = f(s);
    const State k2 = f({s.c + 0.5 * dt * k1.c, s.v + 0.5 * dt * k1.v});
    const State k3 = f({s.c + 0.5 * dt * k2.c, s.v + 0.5 * dt * k2.v});
    const State k4 = f({s.c + dt * k3.c, s.v + dt * k3.v});
    s.c += dt / 6 * (k1.c + 2 * k2.c + 2 * k3.c + k4.c);
    s.v += dt / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v);
  }
  return s;
}

// The pendulum at rest d from the edge (CoP on the edge, at 0; the CoM at -d), pushed with
// F for T, then left with the CoP on the edge: does the CoM come to a stop short of the edge
// and fall back (captured), or go over it? Decided by the sign of the velocity once the
// motion has settled into its diverging mode (the stable one is gone after 8 / omega).
bool captured(const LinearInvertedPendulum& lip, double d, double F, double T) {
  const double w = lip.omega();
  const State end_of_push = integrate({-d, 0.0}, w, 0.0, F / lip.mass, T);
  const State later = integrate(end_of_push, w, 0.0, 0.0, 8.0 / w);
  return later.v < 0 || later.c < -d;  // moving back, or already back past the start
}

// The largest captured force by bisection on the integrated pendulum.
double numerical_bound(const LinearInvertedPendulum& lip, double d, double T) {
  double lo = 0, hi = 1.0;
  while (captured(lip, d, hi, T)) hi *= 2;
  for (int i = 0; i < 45; ++i) {
    const double mid = 0.5 * (lo + hi);
    (captured(lip, d, mid, T) ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(LinearInvertedPendulum, ThePushBoundIsWhereTheIntegratedPendulumStopsBeingCaptured) {
  // the robot of balance.lua (58 kg, CoM 0.817 m, 0.128 m from the edge, 0.1 s) and random ones
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> mass(20, 120), height(0.3, 1.2), edge(0.02, 0.3), duration(0.02, 0.5);
  for (int k = 0; k < 12; ++k) {
    const LinearInvertedPendulum lip = k == 0 ? LinearInvertedPendulum{58.0, 0.817} : LinearInvertedPendulum{mass(rng), height(rng)};
    const double d = k == 0 ? 0.128 : edge(rng), T = k == 0 ? 0.1 : duration(rng);
    const double closed = lip_push_bound(lip, d, T), numerical = numerical_bound(lip, d, T);
    EXPECT_NEAR(closed, numerical, 1e-6 * closed) << "m " << lip.mass << " z " << lip.com_height << " d " << d << " T " << T;
    if (k == 0) {
      EXPECT_NEAR(closed, 304.4, 0.1);  // the figure docs/hqp.md sec. 6.8 quotes
    }
  }
}

TEST(LinearInvertedPendulum, TheCapturePointAfterAPushMatchesTheIntegration) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 50; ++k) {
    const LinearInvertedPendulum lip{40 + 30 * (u(rng) + 1), 0.5 + 0.3 * (u(rng) + 1)};
    const double w = lip.omega(), p = 0.1 * u(rng), F = 300 * u(rng), T = 0.2 * (u(rng) + 1.1);
    const State s0{0.1 * u(rng), 0.3 * u(rng)};
    const State s1 = integrate(s0, w, p, F / lip.mass, T);
    const double xi0 = capture_point(s0.c, s0.v, w) - p;
    EXPECT_NEAR(capture_point_after_push(lip, xi0, F, T), capture_point(s1.c, s1.v, w) - p, 1e-9);
  }
}

TEST(LinearInvertedPendulum, ShortAndLongPushesTendToTheImpulseAndTheStaticLean) {
  const LinearInvertedPendulum lip{58.0, 0.8};
  const double d = 0.1, w = lip.omega();
  // T -> 0: the impulse F T that puts the capture point on the edge, m omega d
  EXPECT_NEAR(lip_push_bound(lip, d, 1e-7) * 1e-7, lip.mass * w * d, 1e-6 * lip.mass * w * d);
  // T -> inf: the force that holds the pendulum leaning on the edge, m g d / z
  EXPECT_NEAR(lip_push_bound(lip, d, 100.0), lip.mass * lip.gravity * d / lip.com_height, 1e-9);
  EXPECT_EQ(lip_push_bound(lip, 0.0, 0.1), 0.0);
}

TEST(LinearInvertedPendulum, BadParametersAreNamed) {
  const auto message = [](auto&& make) { return ::sotvsa::test::message_of<std::invalid_argument>(make); };
  EXPECT_NE(message([] { lip_push_bound({58, 0.0}, 0.1, 0.1); }).find("com_height"), std::string::npos);
  EXPECT_NE(message([] { lip_push_bound({0, 0.8}, 0.1, 0.1); }).find("mass"), std::string::npos);
  EXPECT_NE(message([] { lip_push_bound({58, 0.8}, -0.1, 0.1); }).find("edge_distance"), std::string::npos);
  EXPECT_NE(message([] { lip_push_bound({58, 0.8}, 0.1, 0.0); }).find("duration"), std::string::npos);
}

}  // namespace
}  // namespace sotvsa::sot
