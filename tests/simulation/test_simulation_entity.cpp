// The WholeBodySimulator entity in a graph: a joint PD made of std entities (Constant,
// Sum, Gain) closes the loop through the simulator's state and holds the humanoid
// standing; the graph reproduces the math layer's own loop, and a steady tick allocates
// nothing.
#include <gtest/gtest.h>

#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include "allocation_counter.hpp"
#include "humanoid.hpp"

namespace sotvsa::simulation::test {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using sotvsa::Value;

// robot -> (q_ref - joint_q) -> Kp ; robot.joint_v -> -Kd ; tau = sum -> robot.tau
struct StandingGraph {
  sotvsa::Graph g;
  sotvsa::Entity* robot = nullptr;

  explicit StandingGraph(const JointPd& pd, double drop_height) {
    sotvsa::PluginLoader::instance().load("std");
    sotvsa::PluginLoader::instance().load("simulation");
    robot = &g.create("WholeBodySimulator", "robot");
    robot->set_parameter("drop_height", Value(drop_height));
    robot->set_parameter("urdf", Value(humanoid_path()));
    auto& ref = g.create("Constant", "q_ref");
    ref.set_parameter("value", Value(pd.q_ref));
    auto& error = g.create("Sum", "error");
    error.set_parameter("sign", Value(-1.0));
    auto& kp = g.create("Gain", "kp");
    kp.set_parameter("matrix", Value(MatrixXd(pd.kp.asDiagonal())));
    auto& kd = g.create("Gain", "kd");
    kd.set_parameter("matrix", Value(MatrixXd((-pd.kd).asDiagonal())));
    auto& tau = g.create("Sum", "tau");
    g.plug("q_ref.out", "error.a");
    g.plug("robot.joint_q", "error.b");
    g.plug("error.out", "kp.u");
    g.plug("robot.joint_v", "kd.u");
    g.plug("kp.out", "tau.a");
    g.plug("kd.out", "tau.b");
    g.plug("tau.out", "robot.tau");
    (void)tau;
    g.add_sink(g.signal("robot.q"));
  }
  template <class T>
  T read(const std::string& s) {
    return std::get<T>(g.signal("robot." + s).value_at(g.now()));
  }
};

TEST(WholeBodySimulatorEntity, APdOfStdEntitiesHoldsTheRobotStandingForOneSecond) {
  WholeBodySimulator sim = humanoid_simulator();
  const VectorXd q0 = half_sitting(sim.model(), 0.005);
  JointPd pd(sim, q0);
  StandingGraph graph(pd, 0.005);
  graph.g.run(10000);  // 1 s at 10 kHz
  ASSERT_FALSE(graph.read<bool>("diverged"));
  const VectorXd q = graph.read<VectorXd>("q");
  const VectorXd w = graph.read<VectorXd>("foot_wrenches");
  const VectorXd com = graph.read<VectorXd>("com");
  const VectorXd cops = graph.read<VectorXd>("cops");
  const double weight = sim.model().total_mass * 9.81;
  std::printf("    after 1 s: waist z %.4f m (posture %.4f), sum f_z %.2f N (m g %.2f), CoM (%.4f, %.4f, %.4f)\n",
              q[2], half_sitting(sim.model())[2], w[2] + w[8], weight, com[0], com[1], com[2]);
  // Standing: the waist within 2 cm of half-sitting (the PD's sag under the weight is a
  // few mm), both feet loaded, and the CoM above the support polygon (between the feet,
  // within the soles' length).
  EXPECT_NEAR(q[2], half_sitting(sim.model())[2], 0.02);
  EXPECT_GT(w[2], 0.3 * weight);
  EXPECT_GT(w[8], 0.3 * weight);
  EXPECT_NEAR(w[2] + w[8], weight, 0.02 * weight) << "a residual sway, not a fall";
  EXPECT_LT(std::abs(com[1]), 0.06);
  EXPECT_GT(com[0], -0.09);
  EXPECT_LT(com[0], 0.14);
  EXPECT_EQ(graph.read<VectorXd>("contacts"), VectorXd::Ones(8));
  EXPECT_NEAR(cops[1], -0.06, 0.05);  // right foot (soles: r_sole l_sole)
  EXPECT_NEAR(cops[4], 0.06, 0.05);
}

TEST(WholeBodySimulatorEntity, TheGraphReproducesTheMathLayersLoop) {
  // Tick t: the PD reads the state after t steps, the simulator samples its torques and
  // steps: the same sequence as `tau = pd(state); step(tau)` in C++.
  WholeBodySimulator sim = humanoid_simulator();
  const VectorXd q0 = half_sitting(sim.model(), 0.005);
  sim.set_state(q0, VectorXd::Zero(sim.nv()));
  JointPd pd(sim, q0);
  VectorXd jq(sim.na()), jv(sim.na()), tau(sim.na());
  for (int s = 0; s < 2000; ++s) {
    pd.torques(sim, jq, jv, tau);
    sim.step(tau);
  }
  StandingGraph graph(pd, 0.005);
  graph.g.run(2000);
  const VectorXd q = graph.read<VectorXd>("q"), v = graph.read<VectorXd>("v");
  EXPECT_LT((q - sim.q()).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_LT((v - sim.v()).lpNorm<Eigen::Infinity>(), 1e-9);
  VectorXd joints(sim.na());
  sim.joint_positions(joints);
  EXPECT_LT((graph.read<VectorXd>("joint_q") - joints).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_NEAR(graph.read<double>("energy"), sim.monitors().total_energy(), 1e-9);
}

TEST(WholeBodySimulatorEntity, ASteadyTickAllocatesNothing) {
  WholeBodySimulator sim = humanoid_simulator();
  JointPd pd(sim, half_sitting(sim.model()));
  StandingGraph graph(pd, 0.0);
  graph.g.add_sink(graph.g.signal("robot.com"));
  graph.g.add_sink(graph.g.signal("robot.foot_wrenches"));
  graph.g.run(100);  // warm-up: first computations size the outputs
  EXPECT_EQ(sotvsa::test::allocations_during([&] { for (int i = 0; i < 1000; ++i) graph.g.step(); }), 0);
}

TEST(WholeBodySimulatorEntity, ABadUrdfIsRefusedAndTheRobotKept) {
  sotvsa::PluginLoader::instance().load("simulation");
  sotvsa::Graph g;
  auto& robot = g.create("WholeBodySimulator", "robot");
  robot.set_parameter("urdf", Value(humanoid_path()));
  try {
    robot.set_parameter("urdf", Value(std::string("/nonexistent/robot.urdf")));
    FAIL() << "a missing file must be refused";
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos) << e.what();
  }
  EXPECT_EQ(std::get<VectorXd>(g.signal("robot.q").value_at(0)).size(), 37);
  try {
    robot.set_parameter("stiffness", Value(-1.0));
    FAIL() << "a negative stiffness must be refused";
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("stiffness"), std::string::npos) << e.what();
  }
}

TEST(WholeBodySimulatorEntity, TorquesOfTheWrongSizeAreAnErrorNamingTheInput) {
  sotvsa::PluginLoader::instance().load("simulation");
  sotvsa::Graph g;
  auto& robot = g.create("WholeBodySimulator", "robot");
  robot.set_parameter("urdf", Value(humanoid_path()));
  g.add_sink(g.signal("robot.q"));
  try {
    g.set_constant(g.signal("robot.tau"), Value(VectorXd(VectorXd::Zero(3))));
    g.run(1);
    FAIL() << "3 torques for 30 joints must be refused";
  } catch (const sotvsa::Error& e) {
    EXPECT_NE(std::string(e.what()).find("robot.tau"), std::string::npos) << e.what();
  }
}

TEST(WholeBodySimulatorEntity, ResetAndDropHeightPutTheRobotInItsPosture) {
  sotvsa::PluginLoader::instance().load("simulation");
  sotvsa::Graph g;
  auto& robot = g.create("WholeBodySimulator", "robot");
  robot.set_parameter("urdf", Value(humanoid_path()));
  const double z0 = half_sitting(humanoid_model())[2];
  EXPECT_NEAR(std::get<VectorXd>(g.signal("robot.q").value_at(0))[2], z0, 1e-12);
  robot.set_parameter("drop_height", Value(0.05));  // resets the loaded robot
  EXPECT_NEAR(std::get<VectorXd>(g.signal("robot.q").value_at(0))[2], z0 + 0.05, 1e-12);
  const VectorXd v = std::get<VectorXd>(g.signal("robot.v").value_at(0));
  EXPECT_EQ(v, VectorXd::Zero(36));
  EXPECT_EQ(std::get<VectorXd>(g.signal("robot.contacts").value_at(0)), VectorXd::Zero(8));
  // set_state moves the robot and what is monitored from it (the CoM) at once.
  const VectorXd com = std::get<VectorXd>(g.signal("robot.com").value_at(0));
  VectorXd q = std::get<VectorXd>(g.signal("robot.q").value_at(0));
  q[0] += 0.5;
  robot.call("set_state", {Value(q), Value(v)});
  EXPECT_NEAR(std::get<VectorXd>(g.signal("robot.com").value_at(0))[0], com[0] + 0.5, 1e-12);
}

}  // namespace
}  // namespace sotvsa::simulation::test
