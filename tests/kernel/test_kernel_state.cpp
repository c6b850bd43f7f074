// State and feedback: UnitDelay and Integrator (std plugin) as explicit unit delays,
// sample-then-commit, and loops through them checked against closed forms.
#include "test_entities.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

using namespace sotvsa;
using namespace sotvsa::test;
using Eigen::VectorXd;

class State : public testing::Test {
protected:
  void SetUp() override { load_std(); }
};

TEST_F(State, IntegratorOfAConstantIsAnExactRamp) {
  // dt = 2^-10 and u = 3: every partial sum is exact in binary floating point.
  const double dt = std::ldexp(1.0, -10);
  Graph g(dt);
  g.create("Integrator", "i");
  g.set_constant(g.signal("i.u"), Value(3.0));
  for (Tick t = 0; t < 2000; ++t) {
    ASSERT_EQ(vec(g, "i.x", t)[0], 3.0 * static_cast<double>(t) * dt) << "t = " << t;
    g.step();
  }
}

TEST_F(State, IntegratorStartsFromItsInitialValue) {
  Graph g(0.5);
  Entity& i = g.create("Integrator", "i");
  i.set_parameter("initial", Value(Eigen::VectorXd(Eigen::Vector2d(1.0, -1.0))));
  g.set_constant(g.signal("i.u"), Value(Eigen::VectorXd(Eigen::Vector2d(2.0, 4.0))));
  EXPECT_EQ(vec(g, "i.x", 0), Eigen::Vector2d(1.0, -1.0));
  g.run(2);
  EXPECT_EQ(vec(g, "i.x", 2), Eigen::Vector2d(3.0, 3.0));
}

TEST_F(State, IntegratorResetCommandGoesBackToInitial) {
  Graph g(1.0);
  Entity& i = g.create("Integrator", "i");
  g.set_constant(g.signal("i.u"), Value(1.0));
  g.run(5);
  EXPECT_EQ(vec(g, "i.x", 5)[0], 5.0);
  i.call("reset", {});
  EXPECT_EQ(vec(g, "i.x", 5)[0], 0.0);  // the same tick: the reset is seen at once
}

TEST_F(State, DiscreteFeedbackLoopMatchesTheClosedForm) {
  // x(t+1) = x(t) + dt (r - x(t)), x(0) = 0, r = 1  =>  x(t) = 1 - (1 - dt)^t
  const double dt = 0.01;
  Graph g(dt);
  g.create("Integrator", "x");
  Entity& e = g.create("Sum", "e");  // e = r - x
  e.set_parameter("sign", Value(-1.0));
  g.set_constant(g.signal("e.a"), Value(1.0));
  g.plug("x.x", "e.b");
  g.plug("e.out", "x.u");  // the loop closes through the integrator's state: no cycle
  g.add_sink(g.signal("e.out"));
  for (Tick t = 0; t < 500; ++t) {
    ASSERT_NEAR(vec(g, "x.x", t)[0], 1.0 - std::pow(1.0 - dt, static_cast<double>(t)), 1e-12) << "t = " << t;
    g.step();
  }
}

TEST_F(State, LoopWithoutADelayIsACycle) {
  Graph g;
  g.create("Gain", "k");
  g.create("Sum", "s");
  g.plug("k.out", "s.a");
  try {
    g.plug("s.out", "k.u");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("k.u -> k.out -> s.a -> s.out -> k.u"));
  }
}

TEST_F(State, UnitDelayOutputsTheInputOneTickAgo) {
  Graph g;
  g.add<VecClock>("clk");
  g.create("UnitDelay", "d");
  g.plug("clk.out", "d.u");
  for (Tick t = 0; t < 20; ++t) {
    ASSERT_EQ(vec(g, "d.y", t)[0], t == 0 ? 0.0 : static_cast<double>(t - 1)) << "t = " << t;
    g.step();
  }
}

TEST_F(State, StatefulEntitiesAllSampleBeforeAnyCommits) {
  // Two delays in a row give u(t - 2) only if d2 samples d1's output before d1 commits;
  // d1.y is read by nobody during the tick, so d2's sample is what evaluates it.
  Graph g;
  g.add<VecClock>("clk");
  g.create("UnitDelay", "d1");
  g.create("UnitDelay", "d2");
  g.plug("clk.out", "d1.u");
  g.plug("d1.y", "d2.u");
  std::vector<double> seen;
  for (Tick t = 0; t < 10; ++t) {
    seen.push_back(vec(g, "d2.y", t)[0]);
    g.step();
  }
  EXPECT_THAT(seen, testing::ElementsAre(0, 0, 0, 1, 2, 3, 4, 5, 6, 7));
}

TEST_F(State, DelayFeedbackCounterCountsTicks) {
  // y(t+1) = y(t) + 1 through a UnitDelay: a counter.
  Graph g;
  g.create("UnitDelay", "d");
  Entity& s = g.create("Sum", "s");
  (void)s;
  g.plug("d.y", "s.a");
  g.set_constant(g.signal("s.b"), Value(1.0));
  g.plug("s.out", "d.u");
  g.run(100);
  EXPECT_EQ(vec(g, "d.y", 100)[0], 100.0);
}

TEST_F(State, IntegratorInputOfTheWrongSizeIsReportedWithBothSizes) {
  Graph g;
  g.create("Integrator", "i");
  g.set_constant(g.signal("i.u"), Value(Eigen::VectorXd(Eigen::Vector3d(1, 2, 3))));
  try {
    g.run(1);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("i.u has 3 elements but the state has 1"));
  }
}
