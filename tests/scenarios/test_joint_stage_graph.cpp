// The graph's closed loop (VsaMpc and VsaSimulator entities, plugged as a user plugs
// them) is the same loop as the C++ JointLoop the vsa math tests validate: same unit
// delay, same feed-forward, same settings. Their torque traces agree to rounding, so the
// physics checks on JointLoop (tests/vsa) hold for the graph too.
#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include "vsa/math/awas_model.hpp"
#include "vsa/math/joint_loop.hpp"
#include "vsa/math/maccepa_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

using sotvsa::Graph;
using sotvsa::Tick;
using sotvsa::Value;

struct Loop {
  Graph graph;
  sotvsa::Entity* ref;
  sotvsa::Entity* sim;
  sotvsa::Entity* mpc;
};

void build(Loop& l, const std::string& model, double dist_start) {
  sotvsa::PluginLoader::instance().load("std");
  sotvsa::PluginLoader::instance().load("vsa");
  Graph& g = l.graph;
  l.ref = &g.create("PulseTrain", "ref");
  l.ref->set_parameter("amplitude", 10.0);
  l.ref->set_parameter("period", 0.04);
  l.ref->set_parameter("start", 0.005);
  l.sim = &g.create("VsaSimulator", "sim");
  l.mpc = &g.create("VsaMpc", "mpc");
  l.sim->set_parameter("model", Value(model));
  l.mpc->set_parameter("model", Value(model));
  auto& dist = g.create("Step", "dist");
  dist.set_parameter("amplitude", 3.0);
  dist.set_parameter("start", dist_start);
  g.plug("sim.x", "mpc.x");
  g.plug("sim.dq", "mpc.dq");
  g.plug("sim.ddq", "mpc.ddq");
  g.plug("ref.out", "mpc.tau_ref");
  g.plug("mpc.motor_accel", "sim.motor_accel");
  g.plug("dist.out", "sim.tau_ext");
  g.add_sink(g.signal("mpc.motor_accel"));
}

double scalar(Graph& g, const std::string& path, Tick t) {
  return std::get<Eigen::VectorXd>(g.signal(path).value_at(t))[0];
}

// The graph's loop against JointLoop; a finite `curvature` is set as the MPC entity's
// accel_curvature and as the JointLoop's stiffness-motor barrier curvature. Returns the
// largest torque difference.
double expect_same_loop(const std::string& model_name, const sotvsa::vsa::ActuatorModel& model,
                        double curvature = std::nan("")) {
  Loop l;
  const double dist_start = 0.03;
  build(l, model_name, dist_start);
  Graph& g = l.graph;

  sotvsa::vsa::VsaMpcSettings settings;
  settings.weights = sotvsa::vsa::default_weights(model);
  if (std::isfinite(curvature)) {
    l.mpc->set_parameter("accel_curvature", curvature);
    settings.weights.accel_barrier_curvature[1] = curvature;
  }
  sotvsa::vsa::JointLoop loop(model, settings);
  const auto& lim = model.limits();
  loop.reset(0.0, 0.5 * (lim.x2_min + lim.x2_max));

  g.prepare();
  double worst = 0.0, max_torque = 0.0;
  const Tick ticks = 1000;  // 100 ms: two pulses and the disturbance
  for (Tick t = 0; t < ticks; ++t) {
    const double ref = scalar(g, "ref.out", t);
    const double ext = t * g.dt() >= dist_start ? 3.0 : 0.0;
    g.step();
    const auto& s = loop.step(ref, std::nan(""), ext);
    const double graph_tau = scalar(g, "sim.tau", t + 1);  // the plant after tick t
    worst = std::max(worst, std::abs(graph_tau - s.torque));
    max_torque = std::max(max_torque, std::abs(s.torque));
  }
  EXPECT_GT(max_torque, 9.0) << "the loop did not track the pulses at all";
  EXPECT_LT(worst, 1e-9) << model_name << ": the graph and JointLoop differ by " << worst << " N m";
  return worst;
}

TEST(JointStageGraph, AwasLoopEqualsTheJointLoop) { expect_same_loop("AwAS", sotvsa::vsa::AwasModel{}); }

TEST(JointStageGraph, MaccepaLoopEqualsTheJointLoop) { expect_same_loop("MACCEPA", sotvsa::vsa::MaccepaModel{}); }

// accel_curvature reaches the MPC: the graph with it at 0 is the JointLoop with the C^2
// acceleration barrier alone, and that loop is not the default one (the test would pass
// if the parameter were ignored only if the two settings gave the same trace).
TEST(JointStageGraph, TheAccelerationBarrierCurvatureParameterReachesTheMpc) {
  const sotvsa::vsa::AwasModel model;
  expect_same_loop("AwAS", model, 0.0);
  sotvsa::vsa::VsaMpcSettings flat, smooth;
  flat.weights = smooth.weights = sotvsa::vsa::default_weights(model);
  flat.weights.accel_barrier_curvature[1] = 0.0;
  sotvsa::vsa::JointLoop a(model, flat), b(model, smooth);
  a.reset(0.0, 0.06);
  b.reset(0.0, 0.06);
  double apart = 0.0;
  for (int t = 0; t < 1000; ++t) {
    const double ref = (t >= 50 && (t - 50) % 400 < 200) ? 10.0 : 0.0;
    apart = std::max(apart, std::abs(a.step(ref).torque - b.step(ref).torque));
  }
  EXPECT_GT(apart, 1e-4) << "the two settings give the same loop: the test could not tell";
  Loop l;
  build(l, "AwAS", 0.03);
  EXPECT_THROW(l.mpc->set_parameter("accel_curvature", -1.0), sotvsa::Error);
}

TEST(JointStageGraph, AStiffnessReferenceMovesTheStiffnessAndFreeModeHoldsIt) {
  // At zero torque, free stiffness (the default K_ref = NaN) keeps the rest stiffness K0;
  // K_ref = 1.5 K0 drives the lever there: AwAS K = 2 k r^2 at x1 = 0, so r moves by
  // 13.5 mm, 0.14 s at the 0.1 m/s rate limit; after 0.3 s it has arrived. The weak pull
  // toward mid-range x2 (vsa_mpc.hpp) leaves an offset of ~2 % of K* at these weights
  // (gradient balance 2 n dx2 = 2 w_K e dK/dr): hence the 10 % band.
  double k0 = 0.0;
  for (const bool with_ref : {false, true}) {
    Loop l;
    build(l, "AwAS", 10.0);
    Graph& g = l.graph;
    l.ref->set_parameter("amplitude", 0.0);
    if (with_ref) g.set_constant(g.signal("mpc.K_ref"), Value(1.5 * k0));
    if (!with_ref) k0 = scalar(g, "sim.K", 0);
    g.run(3000);
    const double k = scalar(g, "sim.K", g.now());
    if (with_ref) EXPECT_NEAR(k, 1.5 * k0, 0.1 * 1.5 * k0);
    else EXPECT_NEAR(k, k0, 1e-6 * k0);
  }
  EXPECT_GT(k0, 100.0);
}

TEST(JointStageGraph, ANonFiniteReferenceRaisesTheFaultAndNeverOutputsNaN) {
  Loop l;
  build(l, "MACCEPA", 1.0);
  Graph& g = l.graph;
  g.unplug(g.signal("mpc.tau_ref"));
  g.set_constant(g.signal("mpc.tau_ref"), Value(std::nan("")));
  g.add_sink(g.signal("mpc.fault"));
  g.run(50);
  EXPECT_TRUE(std::get<bool>(g.signal("mpc.fault").value_at(g.now())));
  const auto u = std::get<Eigen::VectorXd>(g.signal("mpc.motor_accel").value_at(g.now()));
  EXPECT_TRUE(u.allFinite());
  EXPECT_TRUE(std::isfinite(scalar(g, "sim.tau", g.now())));
}

TEST(JointStageGraph, AWrongSizeStateIsRefusedWhenPlugged) {
  Loop l;
  build(l, "AwAS", 1.0);
  Graph& g = l.graph;
  try {
    g.plug("sim.tau", "mpc.x");
    FAIL() << "plugging a vector[1] into a vector[4] was accepted";
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot plug sim.tau (vector[1]) into mpc.x (vector[4])"), std::string::npos)
        << e.what();
  }
}

// A source of unfixed size (a Gain with a scalar k) passes the plug check; a vector[3]
// then reaching the vector[1] tau_ref is a fault whose diagnosis names the input and both
// sizes (the MPC took the first element and said "ok").
TEST(JointStageGraph, AWrongSizeArrivingAtRunTimeFaultsAndTheDiagnosisSaysWhy) {
  Loop l;
  build(l, "AwAS", 1.0);
  Graph& g = l.graph;
  auto& three = g.create("Sine", "three");
  three.set_parameter("size", Value(std::int64_t{3}));
  g.create("Gain", "pass");
  g.plug("three.out", "pass.u");
  g.plug("pass.out", "mpc.tau_ref");
  g.add_sink(g.signal("mpc.fault"));
  g.run(5);
  EXPECT_TRUE(std::get<bool>(g.signal("mpc.fault").value_at(g.now())));
  EXPECT_TRUE(std::get<Eigen::VectorXd>(g.signal("mpc.motor_accel").value_at(g.now())).allFinite());
  const std::string why = std::get<std::string>(*l.mpc->call("diagnosis", {}));
  EXPECT_NE(why.find("input mpc.tau_ref got a vector[3] from pass.out but needs a vector[1]"), std::string::npos) << why;
  g.plug("ref.out", "mpc.tau_ref");  // the right size again: the fault clears
  g.run(5);
  EXPECT_FALSE(std::get<bool>(g.signal("mpc.fault").value_at(g.now())));
  EXPECT_EQ(std::get<std::string>(*l.mpc->call("diagnosis", {})), "ok");
}

// A stiffness reference the actuator cannot reach is refused when set, naming the input,
// the value and the range (K_ref = -100 was accepted and drove the spring to a bound);
// NaN (free stiffness) and a reachable value are taken.
TEST(JointStageGraph, AnUnreachableStiffnessReferenceIsRefusedWithItsRange) {
  Loop l;
  build(l, "AwAS", 1.0);
  Graph& g = l.graph;
  for (double bad : {-100.0, 0.0, 1e12, std::numeric_limits<double>::infinity()}) {
    try {
      g.set_constant(g.signal("mpc.K_ref"), Value(bad));
      ADD_FAILURE() << "K_ref = " << bad << " was accepted";
    } catch (const sotvsa::Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("cannot set mpc.K_ref: joint 0 (AwAS) asks "), std::string::npos) << m;
      EXPECT_NE(m.find("outside its range ["), std::string::npos) << m;
      EXPECT_NE(m.find("or NaN for a free stiffness"), std::string::npos) << m;
    }
  }
  g.set_constant(g.signal("mpc.K_ref"), Value(700.0));
  g.set_constant(g.signal("mpc.K_ref"), Value(std::nan("")));
}

// bandwidth = math.huge was refused by the solver's settings with a message that named
// neither the parameter nor the value.
TEST(JointStageGraph, AnInfiniteBandwidthIsRefusedNamingTheParameterAndTheValue) {
  Loop l;
  build(l, "AwAS", 1.0);
  try {
    l.mpc->set_parameter("bandwidth", Value(std::numeric_limits<double>::infinity()));
    FAIL() << "an infinite bandwidth was accepted";
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot set mpc.bandwidth to inf: bandwidth must be finite and > 0"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(std::get<double>(l.mpc->get_parameter("bandwidth")), 1000.0) << "it keeps its value";
  // the same class of hole in the simulator: an infinite inertia, damping or deflection
  for (const char* p : {"inertia", "damping", "x1", "x2"})
    EXPECT_THROW(l.sim->set_parameter(p, Value(std::numeric_limits<double>::infinity())), sotvsa::Error) << p;
}

TEST(JointStageGraph, AnUnknownActuatorModelIsRefusedWithTheChoices) {
  Loop l;
  build(l, "AwAS", 1.0);
  try {
    l.sim->set_parameter("model", Value(std::string("Maccepa")));
    FAIL();
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown actuator model 'Maccepa'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("\"MACCEPA\""), std::string::npos) << e.what();
  }
}

}  // namespace
