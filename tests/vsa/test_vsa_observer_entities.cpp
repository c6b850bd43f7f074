// The torque-offset observer from the graph (VsaMpc / VsaMpcBank `observer_rate` and
// `tau` input, VsaSimulator `tau_out`): paper A.3's loop as scripts/vsa/joint.lua plugs
// it is the C++ JointLoop with the same observer and output torque (to rounding), and the
// bank's joints are the VsaMpc entity's with the same inputs.
#include "vsa/math/awas_model.hpp"
#include "vsa/math/joint_loop.hpp"

#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

using sotvsa::Graph;
using sotvsa::Tick;
using sotvsa::Value;
using Eigen::VectorXd;

double scalar(Graph& g, const std::string& path, Tick t) { return std::get<VectorXd>(g.signal(path).value_at(t))[0]; }

TEST(ObserverEntities, TheGraphsA3LoopIsTheJointLoopWithTheSameObserver) {
  sotvsa::PluginLoader::instance().load("std");
  sotvsa::PluginLoader::instance().load("vsa");
  Graph g;
  auto& ref = g.create("Constant", "ref");
  ref.set_parameter("value", Value(VectorXd(VectorXd::Constant(1, 5.0))));
  g.create("VsaSimulator", "sim");
  auto& mpc = g.create("VsaMpc", "mpc");
  mpc.set_parameter("observer_rate", 1000.0);
  auto& dist = g.create("Step", "dist");
  dist.set_parameter("amplitude", 5.0);
  dist.set_parameter("start", 0.01);
  for (auto [from, to] : {std::pair{"sim.x", "mpc.x"}, {"sim.dq", "mpc.dq"}, {"sim.ddq", "mpc.ddq"}, {"sim.tau", "mpc.tau"},
                          {"ref.out", "mpc.tau_ref"}, {"mpc.motor_accel", "sim.motor_accel"}, {"dist.out", "sim.tau_out"}})
    g.plug(from, to);
  g.add_sink(g.signal("mpc.motor_accel"));
  g.add_sink(g.signal("mpc.tau_offset"));

  sotvsa::vsa::AwasModel model;
  sotvsa::vsa::VsaMpcSettings settings;
  settings.weights = sotvsa::vsa::default_weights(model);
  settings.disturbance_observer_rate = 1000.0;
  sotvsa::vsa::JointLoop loop(model, settings);
  const auto& lim = model.limits();
  loop.reset(0.0, 0.5 * (lim.x2_min + lim.x2_max));

  g.prepare();
  double worst = 0.0, worst_estimate = 0.0;
  for (Tick t = 0; t < 500; ++t) {
    const double d = t * g.dt() >= 0.01 - 1e-12 ? 5.0 : 0.0;
    g.step();
    const auto& s = loop.step(5.0, std::nan(""), 0.0, 0.0, d);
    worst = std::max(worst, std::abs(scalar(g, "sim.tau", t + 1) - s.torque));
    worst_estimate =
        std::max(worst_estimate, std::abs(scalar(g, "mpc.tau_offset", t) - loop.mpc().output().disturbance_estimate));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(worst_estimate, 1e-9);
  // The disturbance was there and the observer took it: 40 ms after the step, 5 N m.
  EXPECT_NEAR(loop.mpc().output().disturbance_estimate, 5.0, 1e-6);
  EXPECT_NEAR(loop.sample().torque, 5.0, 1e-3);
}

TEST(ObserverEntities, ABanksJointObservesAsTheVsaMpcEntity) {
  // The same constant inputs to a two-joint bank and to a VsaMpc, a measured torque 2 N m
  // above the spring model's: joint 1 of the bank (observer on) commands what the VsaMpc
  // (observer on) commands, joint 0 (observer off in a second bank) what it would without.
  sotvsa::PluginLoader::instance().load("std");
  sotvsa::PluginLoader::instance().load("vsa");
  Graph g;
  sotvsa::vsa::AwasModel model;
  const double x1 = 0.005, x2 = 0.06, offset = 2.0;
  const double measured = model.torque(x1, x2) + offset;
  auto& bank = g.create("VsaMpcBank", "bank");
  bank.set_parameter("models", Value(std::string("AwAS AwAS")));
  bank.set_parameter("observer_rate", 500.0);
  auto& plain = g.create("VsaMpcBank", "plain");
  plain.set_parameter("models", Value(std::string("AwAS AwAS")));
  auto& mpc = g.create("VsaMpc", "mpc");
  mpc.set_parameter("observer_rate", 500.0);
  // The references from generators (time-dependent: a pure function of constants would
  // be computed once), 3 N m.
  for (auto [name, size] : {std::pair{"ref1", 1}, {"ref2", 2}}) {
    auto& s = g.create("Sine", name);
    s.set_parameter("size", Value(std::int64_t{size}));
    s.set_parameter("offset", Value(3.0));
    s.set_parameter("amplitude", Value(0.0));
  }
  VectorXd x(8);
  x << x1, x2, 0, 0, x1, x2, 0, 0;
  for (auto* e : {&bank, &plain}) {
    g.set_constant(g.signal(e->name() + ".x"), Value(x));
    g.plug("ref2.out", e->name() + ".tau_ref");
    g.set_constant(g.signal(e->name() + ".tau"), Value(VectorXd(VectorXd::Constant(2, measured))));
    g.add_sink(g.signal(e->name() + ".motor_accel"));
  }
  g.set_constant(g.signal("mpc.x"), Value(VectorXd(x.head<4>())));
  g.plug("ref1.out", "mpc.tau_ref");
  g.set_constant(g.signal("mpc.tau"), Value(VectorXd(VectorXd::Constant(1, measured))));
  g.add_sink(g.signal("mpc.motor_accel"));
  g.add_sink(g.signal("mpc.tau_offset"));
  g.prepare();
  for (int i = 0; i < 20; ++i) {
    g.step();
    const Tick t = g.now() - 1;
    const VectorXd observing = std::get<VectorXd>(g.signal("bank.motor_accel").value_at(t));
    const VectorXd single = std::get<VectorXd>(g.signal("mpc.motor_accel").value_at(t));
    const VectorXd blind = std::get<VectorXd>(g.signal("plain.motor_accel").value_at(t));
    EXPECT_NEAR((observing.segment<2>(2) - single).norm(), 0.0, 1e-9 * model.limits().x1_accel_max);
    EXPECT_NEAR((observing.head<2>() - observing.segment<2>(2)).norm(), 0.0, 1e-9 * model.limits().x1_accel_max);
    if (i > 0) {
      EXPECT_GT(std::abs(observing[0] - blind[0]), 1.0) << "the observer changed nothing at tick " << t;
    }
  }
  const double a = -std::expm1(-500.0 * g.dt());
  EXPECT_NEAR(scalar(g, "mpc.tau_offset", g.now() - 1), offset * (1.0 - std::pow(1.0 - a, 20)), 1e-12);
}

}  // namespace
