// ComViabilityBounds (math/com_viability_bounds.hpp, docs/hqp.md sec. 6.14) against the
// dynamics it promises to keep: the bound's ends are where the held acceleration's capture
// point lands on the box's edges (checked by integrating the held acceleration, not by the
// formula); a linear inverted pendulum integrated exactly (closed form with its CoP held
// each period) that takes any acceleration inside the bounds a CoP in the box can give
// never leaves its viability kernel in 10 s, and the bounds never become empty; a state
// past saving gets the one-sided bound of its fastest return (the CoP on the far edge); and the entity: its outputs are the math layer's,
// a NaN input is a named fault that holds the last bounds, a running graph allocates
// nothing.
#include "sot/math/com_viability_bounds.hpp"

#include "allocation_counter.hpp"
#include "error_of.hpp"

#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>

namespace {

using sotvsa::Value;
using sotvsa::sot::ComViability;
using sotvsa::sot::ComViabilityBounds;

struct Uniform {
  std::mt19937 rng;
  explicit Uniform(unsigned seed) : rng(seed) {}
  double operator()(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
};

// A random pendulum and box: omega from heights 0.6-1 m, boxes 0.1-0.4 m wide around 0,
// horizons from one 1 ms period to 50 ms, margins 5-30 mm.
ComViabilityBounds random_bounds(Uniform& u, double dt) {
  ComViabilityBounds b;
  b.omega = std::sqrt(9.81 / u(0.6, 1.0));
  b.horizon = u(0, 1) < 0.5 ? dt : u(dt, 0.05);
  b.margin = u(0.005, 0.03);
  b.support_min = Eigen::Vector2d(u(-0.2, -0.05), u(-0.2, -0.05));
  b.support_max = Eigen::Vector2d(u(0.05, 0.2), u(0.05, 0.2));
  b.validate();
  return b;
}

// The capture point after the acceleration a is held for h from (c, v): integrated, the
// definition of the bound.
double capture_point_after(double c, double v, double a, double h, double omega) {
  const double c_h = c + v * h + 0.5 * a * h * h;
  const double v_h = v + a * h;
  return c_h + v_h / omega;
}

TEST(ComViabilityBounds, TheBoundsEndsPutTheHorizonsCapturePointOnTheBoxEdges) {
  Uniform u(3);
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const ComViabilityBounds b = random_bounds(u, 1e-3);
    // a state whose capture point is inside the box less the margin, the CoM anywhere in the box
    Eigen::Vector2d c, v;
    for (int k = 0; k < 2; ++k) {
      c[k] = u(b.support_min[k], b.support_max[k]);
      v[k] = b.omega * (u(b.support_min[k] + b.margin, b.support_max[k] - b.margin) - c[k]);
    }
    ComViability out;
    b.compute(c, v, out);
    for (int k = 0; k < 2; ++k) {
      const double lo = b.support_min[k] + b.margin, hi = b.support_max[k] - b.margin;
      ASSERT_TRUE(std::isfinite(out.lower[k]) && std::isfinite(out.upper[k])) << "trial " << trial;
      const double scale = 1e-12 * (1 + std::abs(out.upper[k]) + std::abs(out.lower[k]));
      const double step = 1e-6 * (1 + std::abs(out.upper[k] - out.lower[k]));
      EXPECT_NEAR(capture_point_after(c[k], v[k], out.upper[k], b.horizon, b.omega), hi, 1e-12) << "trial " << trial;
      EXPECT_NEAR(capture_point_after(c[k], v[k], out.lower[k], b.horizon, b.omega), lo, 1e-12) << "trial " << trial;
      // beyond an end the capture point leaves the box, inside it stays
      EXPECT_GT(capture_point_after(c[k], v[k], out.upper[k] + step, b.horizon, b.omega), hi);
      EXPECT_LT(capture_point_after(c[k], v[k], out.lower[k] - step, b.horizon, b.omega), lo);
      const double middle = 0.5 * (out.lower[k] + out.upper[k]);
      const double xi_mid = capture_point_after(c[k], v[k], middle, b.horizon, b.omega);
      EXPECT_TRUE(xi_mid > lo && xi_mid < hi);
      EXPECT_LE(out.lower[k], out.upper[k] + scale);
      EXPECT_NEAR(out.capture_point[k], c[k] + v[k] / b.omega, 1e-15);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 4000);
}

// The exact LIP with the CoP p held for dt: c - p = x, x'' = omega^2 x.
void lip_step(double& c, double& v, double p, double omega, double dt) {
  const double x = c - p, ch = std::cosh(omega * dt), sh = std::sinh(omega * dt);
  c = p + x * ch + v / omega * sh;
  v = x * omega * sh + v * ch;
}

TEST(ComViabilityBounds, APendulumTakingAnyAccelerationInsideTheBoundsStaysViableFor10Seconds) {
  Uniform u(11);
  const double dt = 1e-3;
  long ticks = 0, at_a_bound = 0, near_the_edge = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const ComViabilityBounds b = random_bounds(u, dt);
    const double w2 = b.omega * b.omega;
    // a random state the bounds and the box can both hold (drawn until they can)
    Eigen::Vector2d c, v;
    ComViability out;
    for (int k = 0; k < 2; ++k) {
      for (;;) {
        c[k] = u(b.support_min[k], b.support_max[k]);
        v[k] = b.omega * (u(b.support_min[k] + b.margin, b.support_max[k] - b.margin) - c[k]);
        b.compute(c, v, out);
        const double a_lo = std::max(out.lower[k], w2 * (c[k] - b.support_max[k]));
        const double a_hi = std::min(out.upper[k], w2 * (c[k] - b.support_min[k]));
        if (a_lo <= a_hi) break;
      }
    }
    // each period: an acceleration inside the bounds that a CoP in the box gives (an end of
    // the allowed interval, the other, or anywhere in it), realised by that CoP held for dt
    const int policy = trial % 3;
    for (int tick = 0; tick < 10000; ++tick, ++ticks) {
      b.compute(c, v, out);
      ASSERT_TRUE(out.viable) << "trial " << trial << " tick " << tick;
      for (int k = 0; k < 2; ++k) {
        const double a_lo = std::max(out.lower[k], w2 * (c[k] - b.support_max[k]));
        const double a_hi = std::min(out.upper[k], w2 * (c[k] - b.support_min[k]));
        ASSERT_LE(a_lo, a_hi) << "trial " << trial << " tick " << tick << ": the bounds ask what no CoP gives";
        const double pick = policy == 0 ? u(0, 1) : u(0, 1) < 0.5 ? 0.0 : 1.0;
        const double a = policy == 1 ? a_hi : policy == 2 && pick < 0.5 ? a_lo : a_lo + pick * (a_hi - a_lo);
        if (a == out.upper[k] || a == out.lower[k]) ++at_a_bound;
        const double p = c[k] - a / w2;  // inside the box: a is in omega^2 (c - [hi, lo])
        lip_step(c[k], v[k], p, b.omega, dt);
        const double xi = c[k] + v[k] / b.omega;
        ASSERT_GE(xi, b.support_min[k]) << "trial " << trial << " tick " << tick << " axis " << k;
        ASSERT_LE(xi, b.support_max[k]) << "trial " << trial << " tick " << tick << " axis " << k;
        if (xi > b.support_max[k] - b.margin - 1e-3 || xi < b.support_min[k] + b.margin + 1e-3) ++near_the_edge;
      }
    }
  }
  // the bounds were pressed: taken at their ends, with the capture point at the margin's edge
  EXPECT_GT(at_a_bound, ticks / 10);
  EXPECT_GT(near_the_edge, ticks / 10);
  std::printf("%ld ticks, %ld axis-ticks at a bound, %ld within 1 mm of the margin's edge\n", ticks, at_a_bound,
              near_the_edge);
}

TEST(ComViabilityBounds, AStatePastSavingIsToldItsFastestReturnOneSided) {
  Uniform u(17);
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    ComViabilityBounds b = random_bounds(u, 1e-3);
    b.horizon = std::min(b.horizon, 0.02);
    const double w2 = b.omega * b.omega;
    // the capture point outside the box itself (no CoP in the box turns it back), |v| <= 1 m/s
    const int k = trial % 2, side = (trial / 2) % 2 ? 1 : -1;
    Eigen::Vector2d c(0.0, 0.0), v(0.0, 0.0);
    const double edge = side > 0 ? b.support_max[k] : b.support_min[k];
    const double xi = edge + side * u(1e-4, 0.1);
    v[k] = u(-1, 1);
    c[k] = xi - v[k] / b.omega;
    ComViability out;
    b.compute(c, v, out);
    EXPECT_FALSE(out.viable);
    const double hi = b.support_max[k] - b.margin, lo = b.support_min[k] + b.margin;
    const double K = 0.5 * b.horizon * b.horizon + b.horizon / b.omega;
    const double drift = c[k] + (b.horizon + 1 / b.omega) * v[k];
    // no acceleration a CoP in the box gives brings xi_h inside (checked by integration) ...
    const double hardest = w2 * (c[k] - (side > 0 ? b.support_max[k] : b.support_min[k]));
    const double xi_h = capture_point_after(c[k], v[k], hardest, b.horizon, b.omega);
    EXPECT_TRUE(side > 0 ? xi_h > hi : xi_h < lo) << "trial " << trial;
    EXPECT_TRUE(side > 0 ? (hi - drift) / K < hardest : (lo - drift) / K > hardest);
    // ... so the bound is that fastest return, one-sided
    if (side > 0) {
      EXPECT_EQ(out.lower[k], -std::numeric_limits<double>::infinity());
      EXPECT_EQ(out.upper[k], hardest);
    } else {
      EXPECT_EQ(out.upper[k], std::numeric_limits<double>::infinity());
      EXPECT_EQ(out.lower[k], hardest);
    }
    // the other axis, at rest in the middle, keeps both ends
    EXPECT_TRUE(std::isfinite(out.lower[1 - k]) && std::isfinite(out.upper[1 - k]));
    EXPECT_LE(out.lower[1 - k], out.upper[1 - k]);
    ++checked;
  }
  EXPECT_EQ(checked, 2000);
}

TEST(ComViabilityBounds, AMarginThatLeavesNoBoxIsRefusedByName) {
  ComViabilityBounds b;
  b.support_min = Eigen::Vector2d(-0.1, -0.05);
  b.support_max = Eigen::Vector2d(0.1, 0.05);
  b.margin = 0.06;
  try {
    b.validate();
    FAIL() << "a 0.06 m margin in a 0.1 m wide box was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("along y"), std::string::npos) << e.what();
  }
}

using sotvsa::test::error_of;

// The entity in a graph: its bounds are the math layer's for c' = Jcom dq, its J and drift
// the CoM's x, y rows; a NaN CoM is a named fault that holds the last bounds; a running graph
// whose CoM moves every tick allocates nothing.
TEST(ComViabilityBoundsEntity, TheBoundsAreTheMathLayersANanIsANamedFaultAndATickAllocatesNothing) {
  sotvsa::PluginLoader::instance().load("sot");
  sotvsa::PluginLoader::instance().load("std");
  sotvsa::Graph g;
  auto& vb = g.create("ComViabilityBounds", "vb");
  vb.set_parameter("com_height", Value(0.817));
  vb.set_parameter("horizon", Value(0.01));
  vb.set_parameter("margin", Value(0.02));
  const Eigen::VectorXd support = (Eigen::VectorXd(4) << -0.1, 0.13, -0.128, 0.128).finished();
  vb.set_parameter("support", Value(support));
  std::mt19937 rng(5);
  std::normal_distribution<double> n01;
  Eigen::MatrixXd J(3, 8);
  for (Eigen::Index i = 0; i < J.size(); ++i) J.data()[i] = n01(rng);
  const Eigen::Vector3d drift(0.3, -0.2, 0.1);
  g.set_constant(g.signal("vb.Jcom"), Value(J));
  g.set_constant(g.signal("vb.com_drift"), Value(Eigen::VectorXd(drift)));
  ComViabilityBounds b;
  b.omega = std::sqrt(9.81 / 0.817);
  b.horizon = 0.01;
  b.margin = 0.02;
  b.support_min = Eigen::Vector2d(-0.1, -0.128);
  b.support_max = Eigen::Vector2d(0.13, 0.128);
  const Eigen::Vector3d c(0.02, 0.01, 0.81);
  Eigen::VectorXd last_lower, last_upper;
  Eigen::VectorXd dq(8);
  for (double speed : {0.0, 0.05, 2.0}) {  // at rest, moving, past saving
    for (Eigen::Index i = 0; i < dq.size(); ++i) dq[i] = speed * n01(rng);
    g.set_constant(g.signal("vb.com"), Value(Eigen::VectorXd(c)));
    g.set_constant(g.signal("vb.dq"), Value(dq));
    ComViability expected;
    b.compute(c, J * dq, expected);
    last_lower = std::get<Eigen::VectorXd>(g.signal("vb.lower").value_at(0));
    last_upper = std::get<Eigen::VectorXd>(g.signal("vb.upper").value_at(0));
    EXPECT_EQ(last_lower, Eigen::VectorXd(expected.lower)) << "speed " << speed;
    EXPECT_EQ(last_upper, Eigen::VectorXd(expected.upper)) << "speed " << speed;
    EXPECT_EQ(std::get<bool>(g.signal("vb.viable").value_at(0)), expected.viable) << "speed " << speed;
    EXPECT_EQ(std::get<Eigen::VectorXd>(g.signal("vb.capture_point").value_at(0)),
              Eigen::VectorXd(expected.capture_point));
    EXPECT_FALSE(std::get<bool>(g.signal("vb.fault").value_at(0)));
  }
  EXPECT_FALSE(std::get<bool>(g.signal("vb.viable").value_at(0)));  // 2 m/s: past saving
  EXPECT_EQ(std::get<Eigen::MatrixXd>(g.signal("vb.J").value_at(0)), Eigen::MatrixXd(J.topRows(2)));
  EXPECT_EQ(std::get<Eigen::VectorXd>(g.signal("vb.drift").value_at(0)), Eigen::VectorXd(drift.head(2)));
  EXPECT_EQ(std::get<std::string>(*vb.call("diagnosis", {})), "ok");

  // a NaN CoM: the bounds hold, fault is raised and the diagnosis names the input
  Eigen::VectorXd bad = c;
  bad[1] = std::numeric_limits<double>::quiet_NaN();
  g.set_constant(g.signal("vb.com"), Value(bad));
  EXPECT_EQ(std::get<Eigen::VectorXd>(g.signal("vb.lower").value_at(0)), last_lower);
  EXPECT_EQ(std::get<Eigen::VectorXd>(g.signal("vb.upper").value_at(0)), last_upper);
  EXPECT_TRUE(std::get<bool>(g.signal("vb.fault").value_at(0)));
  const std::string why = std::get<std::string>(*vb.call("diagnosis", {}));
  EXPECT_NE(why.find("com is not finite"), std::string::npos) << why;
  EXPECT_NE(why.find("vb.com"), std::string::npos) << why;

  // parameters: named errors
  EXPECT_NE(error_of([&] { vb.set_parameter("margin", Value(0.2)); }).find("leaves no box"), std::string::npos);
  EXPECT_EQ(std::get<double>(vb.get_parameter("margin")), 0.02);  // refused: the margin stays
  EXPECT_NE(error_of([&] { vb.set_parameter("support", Value(Eigen::VectorXd(
                                                            (Eigen::VectorXd(4) << 0, 0.03, -0.1, 0.1).finished()))); })
                .find("vb.support"),
            std::string::npos);
  EXPECT_NE(error_of([&] { vb.set_parameter("horizon", Value(0.0)); }).find("vb.horizon"), std::string::npos);
  EXPECT_NE(error_of([&] { vb.set_parameter("support", Value(Eigen::VectorXd(Eigen::Vector2d(0, 1)))); })
                .find("x_min, x_max, y_min, y_max"),
            std::string::npos);

  // the CoM moves every tick (a Sine on its 3 coordinates): no allocation
  auto& wave = g.create("Sine", "wave");
  wave.set_parameter("size", Value(std::int64_t{3}));
  wave.set_parameter("frequency", Value(3.0));
  wave.set_parameter("amplitude", Value(0.05));
  g.plug("wave.out", "vb.com");
  g.set_constant(g.signal("vb.dq"), Value(Eigen::VectorXd(0.05 * dq / 2.0)));
  for (const char* s : {"vb.lower", "vb.upper", "vb.J", "vb.drift", "vb.viable", "vb.fault"}) g.add_sink(g.signal(s));
  g.run(20);
  EXPECT_FALSE(std::get<bool>(g.signal("vb.fault").value_at(g.now() - 1)));
  EXPECT_EQ(sotvsa::test::allocations_during([&] { for (int i = 0; i < 200; ++i) g.step(); }), 0);
}

}  // namespace
