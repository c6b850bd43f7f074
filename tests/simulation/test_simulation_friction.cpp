// Friction, unilaterality and the stiff-contact stability of the step, on a block whose
// answers are known in closed form: a 10 kg box (0.4 x 0.4 x 0.2 m) on its four bottom
// corners, pushed horizontally at its base (so that the push does not tip it).
//  - Below mu m g it sticks: it moves only by the anchor springs' deflection F / (4 k_t).
//  - Above, it slides with the Coulomb acceleration (F - mu m g) / m.
//  - Pulled up harder than its weight, it leaves the ground: the ground never pulls.
//  - With a contact stiffness far beyond what an explicit step tolerates at 10 kHz, the
//    (linearly implicit) step still lands it and brings it to rest.
//  - A step of n substeps is n steps of dt / n, reporting their mean force.
//  - The ground is passive: T + U + the contact springs' energy never grows.
#include <gtest/gtest.h>

#include <cstdio>

#include "dynamics/math/urdf.hpp"
#include "simulation/math/whole_body_simulator.hpp"

namespace sotvsa::simulation {
namespace {

constexpr double kMass = 10.0, kG = 9.81;

const char* kBlock = R"(<robot name="block">
  <link name="block">
    <inertial><mass value="10"/><origin xyz="0 0 0.1"/>
      <inertia ixx="0.166666667" ixy="0" ixz="0" iyy="0.166666667" iyz="0" izz="0.266666667"/></inertial>
  </link>
  <joint name="bottom_joint" type="fixed"><parent link="block"/><child link="bottom"/><origin xyz="0 0 0"/></joint>
  <link name="bottom"/>
  <joint name="fl" type="fixed"><parent link="bottom"/><child link="bottom_front_left"/><origin xyz="0.2 0.2 0"/></joint>
  <link name="bottom_front_left"/>
  <joint name="fr" type="fixed"><parent link="bottom"/><child link="bottom_front_right"/><origin xyz="0.2 -0.2 0"/></joint>
  <link name="bottom_front_right"/>
  <joint name="bl" type="fixed"><parent link="bottom"/><child link="bottom_back_left"/><origin xyz="-0.2 0.2 0"/></joint>
  <link name="bottom_back_left"/>
  <joint name="br" type="fixed"><parent link="bottom"/><child link="bottom_back_right"/><origin xyz="-0.2 -0.2 0"/></joint>
  <link name="bottom_back_right"/>
</robot>)";

WholeBodySimulator block(GroundContactParameters contact = {}) {
  dynamics::Model m = dynamics::load_urdf_string(kBlock, dynamics::RootJoint::free_flyer, "block");
  auto feet = sole_corner_feet(m, {"bottom"});
  SimulatorSettings s;
  s.contact = contact;
  s.wrench_frame = "bottom";
  return WholeBodySimulator(std::move(m), std::move(feet), s);
}

// The block at rest at its static penetration m g / (4 k).
void rest(WholeBodySimulator& sim) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[2] = -kMass * kG / (4 * sim.settings().contact.stiffness);
  q[6] = 1;
  sim.set_state(q, Eigen::VectorXd::Zero(6));
  const Eigen::VectorXd none(0);
  for (int s = 0; s < 1000; ++s) sim.step(none);  // 0.1 s: anchors set, transients gone
}

Vector6d push(double fx, double fz = 0) {
  Vector6d w = Vector6d::Zero();
  w[0] = fx;
  w[2] = fz;
  return w;
}

TEST(Friction, BelowTheFrictionLimitTheBlockSticks) {
  WholeBodySimulator sim = block();
  rest(sim);
  const GroundContactParameters& c = sim.settings().contact;
  const double force = 0.5 * c.friction * kMass * kG;
  const double x0 = sim.q()[0];
  const Eigen::VectorXd none(0);
  for (int s = 0; s < 5000; ++s) sim.step(none, push(force));  // 0.5 s
  const double moved = sim.q()[0] - x0;
  const double elastic = force / (4 * c.tangential_stiffness);
  std::printf("    F = 0.5 mu m g = %.2f N: moved %.4e m, the springs' deflection F / (4 k_t) = %.4e m\n", force,
              moved, elastic);
  for (int i = 0; i < sim.npoints(); ++i) EXPECT_EQ(sim.point_mode(i), ContactMode::stick);
  EXPECT_NEAR(moved, elastic, 0.01 * elastic);
  EXPECT_LT(std::abs(sim.v()[0]), 1e-6);
  EXPECT_NEAR(sim.foot_wrench(0)[0], -force, 1e-3 * force) << "the ground holds the push";
}

TEST(Friction, AboveTheFrictionLimitTheBlockSlidesWithTheCoulombAcceleration) {
  WholeBodySimulator sim = block();
  rest(sim);
  const GroundContactParameters& c = sim.settings().contact;
  const double force = 1.5 * c.friction * kMass * kG;
  const Eigen::VectorXd none(0);
  for (int s = 0; s < 1000; ++s) sim.step(none, push(force));  // 0.1 s: breaking loose
  const double v1 = sim.monitors().com_velocity.x();
  for (int s = 0; s < 3000; ++s) sim.step(none, push(force));  // 0.3 s of sliding
  const double v2 = sim.monitors().com_velocity.x();
  const double a = (v2 - v1) / 0.3, expected = (force - c.friction * kMass * kG) / kMass;
  std::printf("    F = 1.5 mu m g = %.2f N: acceleration %.5f m/s^2, Coulomb (F - mu m g) / m = %.5f m/s^2\n", force,
              a, expected);
  for (int i = 0; i < sim.npoints(); ++i) EXPECT_EQ(sim.point_mode(i), ContactMode::slip);
  // Sliding, the friction is mu times the normal force, which carries m g exactly once
  // the block is at vertical rest: the only error is the O(h) of the step.
  EXPECT_NEAR(a, expected, 1e-3 * expected);
  EXPECT_NEAR(-sim.foot_wrench(0)[0], c.friction * sim.foot_wrench(0)[2], 1e-6 * kMass * kG);
}

TEST(Friction, TheGroundNeverPullsABlockThatIsLiftedOff) {
  WholeBodySimulator sim = block();
  rest(sim);
  const Eigen::VectorXd none(0);
  double min_fz = 1e300;
  int airborne_step = -1;
  for (int s = 0; s < 500; ++s) {
    sim.step(none, push(0, 2 * kMass * kG));  // twice its weight, upward
    for (int i = 0; i < sim.npoints(); ++i) min_fz = std::min(min_fz, sim.point_force(i).z());
    if (airborne_step < 0 && !sim.foot_in_contact(0)) airborne_step = s;
  }
  std::printf("    smallest normal force %.3e N; airborne after %d steps\n", min_fz, airborne_step);
  EXPECT_GE(min_fz, 0.0);
  ASSERT_GE(airborne_step, 0);
  EXPECT_EQ(sim.foot_wrench(0), Vector6d::Zero());
  // Free of the ground: 2 m g up, m g down.
  const double t = 0.05 - airborne_step * 1e-4;
  EXPECT_GT(sim.monitors().com_velocity.z(), 0.9 * kG * t);
}

TEST(Friction, AContactFarTooStiffForAnExplicitStepStillComesToRest) {
  // k = 1e9 N/m per corner: the vertical mode alone has omega h = sqrt(4 k / m) h = 2,
  // the limit of an explicit (symplectic Euler) step; 1e10 is 3.2 times beyond it. And a
  // damping far beyond an explicit step's limit c h / m < 2: c_t = 1e6 N s/m per corner
  // gives 4 c_t h / m = 40, d = 1000 s/m a normal damping k d delta at rest of 2.5e4 N s/m
  // per corner (4 c h / m = 1). The linearly implicit step is stable for any stiffness
  // and damping: dropped from 1 cm, the block must come to rest at m g / (4 k).
  // (The heavily damped case is overdamped: it creeps to rest with the time constant
  // d delta = 0.12 s, so it runs 2 s instead of 0.5 s.)
  struct Case {
    double k, d, c_t;
    int steps;
  };
  for (const Case& cs : {Case{1e9, 30, 2e3, 5000}, Case{1e10, 30, 2e3, 5000}, Case{2e5, 1000, 1e6, 20000}}) {
    GroundContactParameters c;
    c.stiffness = cs.k;
    c.tangential_stiffness = cs.k;
    c.dissipation = cs.d;
    c.tangential_damping = cs.c_t;
    WholeBodySimulator sim = block(c);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
    q[2] = 0.01;
    q[6] = 1;
    sim.set_state(q, Eigen::VectorXd::Zero(6));
    const Eigen::VectorXd none(0);
    for (int s = 0; s < cs.steps; ++s) sim.step(none);
    ASSERT_EQ(sim.status(), SimulationStatus::ok) << cs.k;
    const double expected = kMass * kG / (4 * cs.k);
    std::printf("    k %.0e N/m (omega h %.2g), d %.0f s/m, c_t %.0e N s/m (4 c_t h / m %.2f): penetration %.4e m, "
                "m g / (4 k) %.4e m, |v| %.1e\n",
                cs.k, std::sqrt(4 * cs.k / kMass) * 1e-4, cs.d, cs.c_t, 4 * cs.c_t * 1e-4 / kMass, -sim.q()[2],
                expected, sim.v().norm());
    EXPECT_NEAR(-sim.q()[2], expected, 1e-3 * expected);
    EXPECT_LT(sim.v().norm(), 1e-6);
  }
}

TEST(Friction, ANonFiniteTorqueStopsTheSimulationWithAStatusNotAnException) {
  WholeBodySimulator sim = block();
  rest(sim);
  const Eigen::VectorXd q_before = sim.q();
  Vector6d w = push(std::nan(""));
  const Eigen::VectorXd none(0);
  sim.step(none, w);
  EXPECT_EQ(sim.status(), SimulationStatus::diverged);
  EXPECT_EQ(sim.q(), q_before) << "the last good state is kept";
  sim.step(none);  // and further steps do nothing
  EXPECT_EQ(sim.q(), q_before);
  sim.set_state(q_before, Eigen::VectorXd::Zero(6));
  EXPECT_EQ(sim.status(), SimulationStatus::ok);
}

TEST(Friction, TheGroundIsPassive) {
  // Dropped tilted, spinning and sliding, so that the corners land one by one, slip,
  // stick and bounce: no step may add energy (kinetic + potential + the elastic energy of
  // the normal and anchor springs), with or without the contact's damping.
  for (const double damping : {1.0, 0.0}) {
    GroundContactParameters c;
    c.dissipation *= damping;
    c.tangential_damping *= damping;
    WholeBodySimulator sim = block(c);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(7), v = Eigen::VectorXd::Zero(6);
    q[2] = 0.021;  // the low corners 1 mm above the ground
    q[3] = 0.05;   // tilted about x by 0.1 rad
    q[6] = 1;
    v[0] = 0.5;
    v[5] = 2.0;
    sim.set_state(q, v);
    auto energy = [&] {
      const SimulationMonitors& m = sim.monitors();
      return m.total_energy() + m.contact_energy;
    };
    const double e0 = energy();
    double previous = e0, worst_gain = 0;
    const Eigen::VectorXd none(0);
    for (int s = 0; s < 5000; ++s) {
      sim.step(none);
      const double e = energy();
      worst_gain = std::max(worst_gain, e - previous);
      previous = e;
    }
    std::printf("    contact damping %s: energy %.4f J -> %.4f J, largest gain in a step %.1e J\n",
                damping > 0 ? "on " : "off", e0, previous, worst_gain);
    EXPECT_LT(worst_gain, 1e-9);
    EXPECT_LT(previous, e0);
  }
}

TEST(Friction, AStepOfSubstepsIsStepsOfTheShorterTime) {
  dynamics::Model m = dynamics::load_urdf_string(kBlock, dynamics::RootJoint::free_flyer, "block");
  SimulatorSettings coarse, fine;
  coarse.dt = 1e-4;
  coarse.substeps = 4;
  fine.dt = 2.5e-5;
  WholeBodySimulator a(m, sole_corner_feet(m, {"bottom"}), coarse), b(m, sole_corner_feet(m, {"bottom"}), fine);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7), v = Eigen::VectorXd::Zero(6);
  q[2] = 0.002;
  q[3] = 0.05;  // tilted: the corners land one after the other
  q[6] = 1;
  v[0] = 0.3;   // and sliding
  a.set_state(q, v);
  b.set_state(q, v);
  const Eigen::VectorXd none(0);
  double worst_force = 0;
  for (int s = 0; s < 1000; ++s) {
    a.step(none);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) {
      b.step(none);
      mean += b.point_force(0) / 4;
    }
    worst_force = std::max(worst_force, (a.point_force(0) - mean).norm());
  }
  EXPECT_LT((a.q() - b.q()).lpNorm<Eigen::Infinity>(), 1e-13);
  EXPECT_LT((a.v() - b.v()).lpNorm<Eigen::Infinity>(), 1e-11);
  EXPECT_LT(worst_force, 1e-9 * kMass * kG);
}

}  // namespace
}  // namespace sotvsa::simulation

namespace sotvsa::simulation {
namespace {

// A joint carrying only massless links moves no inertia: M gets a zero column and the
// articulated-body recursion would divide by zero, so the simulator refuses the model
// and names the joint.
TEST(SimulatorModel, AJointThatMovesNoInertiaIsRefusedByName) {
  std::string urdf = kBlock;
  urdf.insert(urdf.rfind("</robot>"),
              "<joint name=\"flap_joint\" type=\"revolute\"><parent link=\"block\"/><child link=\"flap\"/>"
              "<axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>"
              "<link name=\"flap\"/>");
  dynamics::Model m = dynamics::load_urdf_string(urdf, dynamics::RootJoint::free_flyer, "block");
  ASSERT_EQ(m.joints_moving_no_inertia(), std::vector<std::string>{"flap_joint"});
  auto feet = sole_corner_feet(m, {"bottom"});
  try {
    WholeBodySimulator sim(std::move(m), std::move(feet), SimulatorSettings{});
    FAIL() << "accepted a joint that moves no inertia";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'flap_joint'"), std::string::npos) << what;
    EXPECT_NE(what.find("singular"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace sotvsa::simulation
