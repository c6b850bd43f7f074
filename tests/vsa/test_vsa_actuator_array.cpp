// ActuatorArray and the VsaActuatorArray entity: the VSAs of a whole robot, whose links
// are the joints of the whole-body simulator.
//
// Math: with the link held still the array is ActuatorPlant's motors and spring; the
// torque is the spring law at (theta1 - q, x2) for any joint state from outside; the
// motors stay within their limits; "rest at torque" gives the wanted torques; bad inputs
// are flagged, not propagated. Graph: the HRP-2-sized humanoid stands on 30 VSAs, each
// tracking a joint PD's torque with its own VsaMpc.
#include <gtest/gtest.h>

#include "vsa/math/actuator_array.hpp"
#include "vsa/math/reachable_torque.hpp"
#include "vsa/math/actuator_plant.hpp"
#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/sea_model.hpp"

#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include "allocation_counter.hpp"
#include "dynamics/math/kinematics.hpp"
#include "../simulation/humanoid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <sstream>

namespace sotvsa::vsa {
namespace {

using Eigen::VectorXd;

std::vector<std::unique_ptr<ActuatorModel>> three_models() {
  std::vector<std::unique_ptr<ActuatorModel>> m;
  m.push_back(std::make_unique<AwasModel>());
  m.push_back(std::make_unique<MaccepaModel>());
  m.push_back(std::make_unique<SeaModel>());
  return m;
}

// Commands that sweep through the limits: a chirp on motor 1 and a 1 Hz wave on motor 2,
// 1.5 times the acceleration limits at their peaks, so saturation (acceleration and
// rate) is exercised, and x2 cruising at its rate limit for 0.4 s reaches AwAS's end stop
// (0.04 m from mid-range at 0.1 m/s).
Eigen::Vector2d test_command(const ActuatorModel& m, int k) {
  const double t = k * 1e-4;
  const ActuatorLimits& l = m.limits();
  return {1.5 * l.x1_accel_max * std::sin(2 * M_PI * (5 + 40 * t) * t),
          1.5 * l.x2_accel_max * std::sin(2 * M_PI * t)};
}

TEST(ActuatorArray, WithTheLinkHeldStillItIsActuatorPlantsMotorsAndSpring) {
  // The reference: ActuatorPlant with a link of 1e30 kg m^2 (it moves by tau / I t^2 <
  // 1e-26 rad in 1 s), same model, same commands, same sub-steps.
  ActuatorArray array(three_models(), 1e-4, 4);
  const double q[3] = {0.3, -0.7, 1.2};
  std::vector<std::unique_ptr<ActuatorPlant>> plants;
  for (int i = 0; i < 3; ++i) {
    plants.push_back(std::make_unique<ActuatorPlant>(array.model(i), 1e-4, 4, LinkParameters{1e30, 0.0}));
    const double x2 = array.nominal_x2(i);
    plants[i]->reset(0.05, x2, q[i]);
    array.reset(i, 0.05, x2, q[i]);
  }
  const VectorXd qv = Eigen::Map<const VectorXd>(q, 3), zero = VectorXd::Zero(3);
  VectorXd u(6);
  double worst_x = 0.0, worst_tau = 0.0, worst_K = 0.0;
  int saturated_ticks = 0, end_stop_ticks = 0;
  for (int k = 0; k < 10000; ++k) {
    for (int i = 0; i < 3; ++i) u.segment<2>(2 * i) = test_command(array.model(i), k);
    array.step(u);
    array.evaluate(qv, zero);
    for (int i = 0; i < 3; ++i) {
      const PlantOutput& y = plants[i]->step(u.segment<2>(2 * i), 0.0);
      worst_x = std::max(worst_x, (array.spring_state().col(i) - y.spring_state).lpNorm<Eigen::Infinity>());
      worst_tau = std::max(worst_tau, std::abs(array.torque()[i] - y.torque));
      worst_K = std::max(worst_K, std::abs(array.stiffness()[i] - y.stiffness));
      EXPECT_EQ(array.flags(i).motor_saturated, y.motor_saturated) << "joint " << i << " tick " << k;
      saturated_ticks += y.motor_saturated;
      end_stop_ticks += array.flags(i).end_stop;
    }
  }
  std::printf("    worst |x - x_plant| %.2e, |tau - tau_plant| %.2e N m, |K - K_plant| %.2e; %d saturated, %d end-stop "
              "joint-ticks\n", worst_x, worst_tau, worst_K, saturated_ticks, end_stop_ticks);
  EXPECT_GT(saturated_ticks, 100) << "the commands must exercise the limits";
  EXPECT_GT(end_stop_ticks, 0);
  // Same operations in the same order on the motors; only q differs, by < 1e-26 rad.
  EXPECT_LT(worst_x, 1e-12);
  EXPECT_LT(worst_tau, 1e-9);
  EXPECT_LT(worst_K, 1e-9);
}

TEST(ActuatorArray, TheTorqueIsTheSpringLawAtTheRobotsJointState) {
  ActuatorArray array(three_models(), 1e-4);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    VectorXd q(3), v(3);
    for (int i = 0; i < 3; ++i) {
      const ActuatorLimits& l = array.model(i).limits();
      MotorState s;
      q[i] = 2.0 * uni(rng);
      v[i] = 3.0 * uni(rng);
      s.theta1 = q[i] + 0.2 * uni(rng);
      s.theta1_rate = 5.0 * uni(rng);
      s.x2 = array.nominal_x2(i) + (std::isfinite(l.x2_max) ? 0.4 * (l.x2_max - l.x2_min) * uni(rng) : 0.0);
      s.x2_rate = 0.05 * uni(rng);
      array.set_motor_state(i, s);
    }
    array.evaluate(q, v);
    for (int i = 0; i < 3; ++i) {
      const MotorState& s = array.motors(i);
      const double x1 = s.theta1 - q[i];
      EXPECT_EQ(array.torque()[i], array.model(i).torque(x1, s.x2));
      EXPECT_EQ(array.stiffness()[i], array.model(i).stiffness(x1, s.x2));
      const Eigen::Vector4d expected(x1, s.x2, s.theta1_rate - v[i], s.x2_rate);
      EXPECT_EQ(Eigen::Vector4d(array.spring_state().col(i)), expected);
    }
  }
}

TEST(ActuatorArray, TheMotorsStayWithinTheirLimits) {
  ActuatorArray array(three_models(), 1e-4);
  VectorXd u(6);
  double lowest[3] = {0, 0, 0}, highest[3] = {0, 0, 0};  // x2' reached on each side
  for (int k = 0; k < 10000; ++k) {  // 1 s of commands beyond every limit
    std::vector<MotorState> before;
    for (int i = 0; i < 3; ++i) {
      before.push_back(array.motors(i));
      u.segment<2>(2 * i) = 10.0 * test_command(array.model(i), k);
    }
    array.step(u);
    for (int i = 0; i < 3; ++i) {
      const ActuatorLimits& l = array.model(i).limits();
      const MotorState& s = array.motors(i);
      ASSERT_LE(std::abs(s.theta1_rate), l.x1_rate_max) << "joint " << i << " tick " << k;
      ASSERT_LE(s.x2_rate, l.x2_rate_max);          // raising x2
      ASSERT_GE(s.x2_rate, -l.x2_rate_down_max);    // lowering it (MACCEPA: 0.7 m/s)
      ASSERT_GE(s.x2, l.x2_min);
      ASSERT_LE(s.x2, l.x2_max);
      // The acceleration limit: a rate change within a_max dt (an end stop zeroes x2').
      ASSERT_LE(std::abs(s.theta1_rate - before[i].theta1_rate), l.x1_accel_max * 1e-4 * (1 + 1e-12));
      if (!array.flags(i).end_stop) {
        ASSERT_LE(std::abs(s.x2_rate - before[i].x2_rate), l.x2_accel_max * 1e-4 * (1 + 1e-12));
      }
      lowest[i] = std::min(lowest[i], s.x2_rate);
      highest[i] = std::max(highest[i], s.x2_rate);
    }
  }
  // AwAS and MACCEPA reach each side's own rate limit (MACCEPA: 0.1 m/s up, 0.7 down)
  for (int i = 0; i < 2; ++i) {
    const ActuatorLimits& l = array.model(i).limits();
    EXPECT_DOUBLE_EQ(highest[i], l.x2_rate_max) << "joint " << i;
    EXPECT_DOUBLE_EQ(lowest[i], -l.x2_rate_down_max) << "joint " << i;
  }
}

TEST(ActuatorArray, RestAtTorqueGivesTheWantedTorqueAtTheCurrentJointPosition) {
  ActuatorArray array(three_models(), 1e-4);
  const VectorXd q = (VectorXd(3) << 0.4, -0.9, 0.8).finished();
  for (const double scale : {-0.8, -0.1, 0.0, 0.3, 0.9}) {
    VectorXd torque(3);
    for (int i = 0; i < 3; ++i) {  // a fraction of what the range can give at the nominal x2
      const ActuatorLimits& l = array.model(i).limits();
      torque[i] = scale * array.model(i).torque(scale > 0 ? l.x1_max : l.x1_min, array.nominal_x2(i)) *
                  (scale > 0 ? 1 : -1);
    }
    array.rest_at_torque(torque, q);
    array.evaluate(q, VectorXd::Zero(3));
    for (int i = 0; i < 3; ++i) {
      // Bisection to the spacing of doubles in x1: the error is K * 1 ulp of x1.
      EXPECT_NEAR(array.torque()[i], torque[i], 1e-9 * (1 + std::abs(torque[i]))) << "joint " << i;
      EXPECT_EQ(array.motors(i).theta1_rate, 0.0);
      EXPECT_EQ(array.motors(i).x2_rate, 0.0);
      EXPECT_EQ(array.motors(i).x2, array.nominal_x2(i)) << "rest_at_torque keeps the stiffness coordinate";
    }
  }
  // Out of reach (AwAS at mid-range: 360 N m sin(0.5) = 173 N m at most): refused, naming
  // the joint, and nothing moved.
  const double theta1 = array.motors(1).theta1;
  try {
    array.rest_at_torque((VectorXd(3) << 500.0, 0.0, 0.0).finished(), q);
    FAIL() << "500 N m is beyond AwAS at mid stiffness";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("joint 0"), std::string::npos) << e.what();
  }
  EXPECT_EQ(array.motors(1).theta1, theta1);
}

TEST(ActuatorArray, NonFiniteInputsAreFlaggedAndNeverPropagated) {
  ActuatorArray array(three_models(), 1e-4);
  ActuatorArray reference(three_models(), 1e-4);
  const VectorXd q = VectorXd::Constant(3, 0.2), v = VectorXd::Zero(3);
  VectorXd u = VectorXd::Constant(6, 10.0), u_ref = u;
  u[2] = std::nan("");  // joint 1, motor 1
  u_ref[2] = 0.0;       // what a non-finite command is taken as
  array.step(u);
  reference.step(u_ref);
  EXPECT_TRUE(array.flags(1).bad_command);
  EXPECT_FALSE(array.flags(0).bad_command);
  EXPECT_EQ(array.motors(1).theta1, reference.motors(1).theta1);
  EXPECT_EQ(array.motors(1).x2, reference.motors(1).x2);
  array.evaluate(q, v);
  const VectorXd torque = array.torque();
  VectorXd q_bad = q;
  q_bad[2] = std::numeric_limits<double>::infinity();
  array.step(VectorXd::Constant(6, 100.0));
  array.evaluate(q_bad, v);
  EXPECT_TRUE(array.flags(2).bad_link_state);
  EXPECT_EQ(array.torque()[2], torque[2]) << "the last good torque is held";
  EXPECT_TRUE(array.torque().allFinite());
  EXPECT_TRUE(array.spring_state().allFinite());
  EXPECT_TRUE(array.any_fault());
  array.evaluate(q, v);
  EXPECT_FALSE(array.flags(2).bad_link_state);
}

TEST(ActuatorArray, ATickAllocatesNothing) {
  ActuatorArray array(three_models(), 1e-4);
  VectorXd u(6), q = VectorXd::Constant(3, 0.1), v = VectorXd::Zero(3);
  long n = 0;
  {
    sotvsa::test::AllocationCounter counter;
    for (int k = 0; k < 1000; ++k) {
      for (int i = 0; i < 3; ++i) u.segment<2>(2 * i) = test_command(array.model(i), k);
      array.step(u);
      array.evaluate(q, v);
    }
    n = counter.count();
  }
  EXPECT_EQ(n, 0);
}

// ---------------------------------------------------------------------------------------
// The graph: WholeBodySimulator + VsaActuatorArray + 30 VsaMpc, a joint PD of std
// entities giving the torque references.

using simulation::WholeBodySimulator;
using simulation::test::JointPd;
using sotvsa::Value;

// The paper's assignment (§V-B): AwAS on the hips, MACCEPA on the knees; AwAS wherever a
// joint carries the body (ankles, chest: stiffness up to 2000 N m/rad), and AwAS on the
// arms and head too (their torques are a few N m, far inside its range).
std::string actuator_for(const std::string& joint) {
  if (joint.find("knee") != std::string::npos) return "MACCEPA";
  return "AwAS";
}

// A VsaActuatorArray "vsa" of `models` between the WholeBodySimulator "robot" and its
// torques, every actuator at rest holding tau_rest.
sotvsa::Entity& add_actuators(sotvsa::Graph& g, const std::string& models, const VectorXd& tau_rest) {
  auto& array = g.create("VsaActuatorArray", "vsa");
  array.set_parameter("models", Value(models));
  g.plug("robot.joint_q", "vsa.joint_q");
  g.plug("robot.joint_v", "vsa.joint_v");
  g.plug("vsa.tau", "robot.tau");
  array.call("rest_at_torque", {Value(tau_rest)});
  return array;
}

struct VsaStandingGraph {
  sotvsa::Graph g;
  int na = 0;

  VsaStandingGraph(const WholeBodySimulator& model_sim, const JointPd& pd, const VectorXd& q, const VectorXd& v,
                   const VectorXd& tau_rest) {
    auto& loader = sotvsa::PluginLoader::instance();
    loader.load("std");
    loader.load("simulation");
    loader.load("vsa");
    na = model_sim.na();
    auto& robot = g.create("WholeBodySimulator", "robot");
    robot.set_parameter("urdf", Value(simulation::test::humanoid_path()));
    robot.call("set_state", {Value(q), Value(v)});
    // tau_ref = Kp (q_ref - q) - Kd q'
    g.create("Constant", "q_ref").set_parameter("value", Value(pd.q_ref));
    g.create("Sum", "error").set_parameter("sign", Value(-1.0));
    g.create("Gain", "kp").set_parameter("matrix", Value(Eigen::MatrixXd(pd.kp.asDiagonal())));
    g.create("Gain", "kd").set_parameter("matrix", Value(Eigen::MatrixXd((-pd.kd).asDiagonal())));
    g.create("Sum", "tau_ref");
    g.plug("q_ref.out", "error.a");
    g.plug("robot.joint_q", "error.b");
    g.plug("error.out", "kp.u");
    g.plug("robot.joint_v", "kd.u");
    g.plug("kp.out", "tau_ref.a");
    g.plug("kd.out", "tau_ref.b");
    // The actuators between the PD and the robot.
    std::string models;
    const dynamics::Model& m = model_sim.model();
    for (int a = 0; a < na; ++a)
      models += actuator_for(m.bodies[m.dof_body[model_sim.actuated_dofs()[a]]].joint_name) + " ";
    add_actuators(g, models, tau_rest);
    std::istringstream names(models);
    for (int i = 0; i < na; ++i) {
      const std::string s = std::to_string(i);
      std::string model;
      names >> model;
      auto& sel = g.create("Selection", "tau_ref_" + s);
      sel.set_parameter("start", Value(std::int64_t{i}));
      sel.set_parameter("length", Value(std::int64_t{1}));
      g.plug("tau_ref.out", "tau_ref_" + s + ".u");
      g.create("VsaMpc", "mpc_" + s).set_parameter("model", Value(model));
      g.plug("tau_ref_" + s + ".out", "mpc_" + s + ".tau_ref");
      g.plug("vsa.x_" + s, "mpc_" + s + ".x");
      g.plug("vsa.dq_" + s, "mpc_" + s + ".dq");
      g.plug("vsa.ddq_" + s, "mpc_" + s + ".ddq");
      g.plug("mpc_" + s + ".motor_accel", "vsa.motor_accel_" + s);
      g.add_sink(g.signal("mpc_" + s + ".motor_accel"));
    }
    g.add_sink(g.signal("robot.q"));
    g.prepare();
  }
  template <class T>
  T read(const std::string& s) {
    return std::get<T>(g.signal(s).value_at(g.now()));
  }
};

// The joint PD the VSAs track. Its stiffnesses are the simulation tests' (JointPd: 3000
// N m/rad on legs and chest, ...), its damping at most 0.5 of critical for the joint's own
// inertia M_jj. JointPd's leg and chest damping (up to 0.1 M_jj / h, ~1500 N m s/rad, to
// damp the standing sway of a robot on ideal torque sources) needs a torque that follows
// the reference within a tick; behind a VSA the torque lags by the MPC's response (~1 ms),
// and the loop q' -> Kd -> VSA -> q' rings at ~200 Hz: measured, chest pitch diverges
// within 15 ms at the cap 0.04 M_jj / h (Kd 630) and at damping ratio 1.0, and holds at
// 0.3, 0.5 and 0.7 (same results to 1e-3 N m).
JointPd vsa_joint_pd(const WholeBodySimulator& sim, const Eigen::VectorXd& q_posture, double damping_ratio = 0.5) {
  JointPd pd(sim, q_posture);
  dynamics::Data d(sim.model());
  dynamics::crba(sim.model(), d, q_posture);
  for (int a = 0; a < sim.na(); ++a) {
    const int k = sim.actuated_dofs()[a];
    pd.kd[a] = std::min(pd.kd[a], 2 * damping_ratio * std::sqrt(pd.kp[a] * d.M(k, k)));
  }
  return pd;
}

TEST(VsaActuatorArrayEntity, TheHumanoidStandsOnThirtyVsasTrackingAJointPd) {
  // The equilibrium to start from: the robot on ideal torque sources under the
  // simulation tests' PD, 1 s from half-sitting. The springs start at rest at the VSA
  // PD's torques in that state ("rest at torque"), so the loop starts in equilibrium.
  WholeBodySimulator sim = simulation::test::humanoid_simulator();
  const VectorXd q_half = simulation::test::half_sitting(sim.model());
  sim.set_state(q_half, VectorXd::Zero(sim.nv()));
  const JointPd settle_pd(sim, q_half);
  const JointPd pd = vsa_joint_pd(sim, q_half);
  const int na = sim.na();
  VectorXd jq(na), jv(na), tau(na);
  for (int k = 0; k < 10000; ++k) {
    settle_pd.torques(sim, jq, jv, tau);
    sim.step(tau);
  }
  const VectorXd q0 = sim.q(), v0 = sim.v();
  pd.torques(sim, jq, jv, tau);
  std::printf("    settled on torque sources: waist z %.5f m, |v| %.1e, |tau| max %.1f N m\n", q0[2],
              v0.lpNorm<Eigen::Infinity>(), tau.lpNorm<Eigen::Infinity>());

  // The independent reference: the same PD on ideal torque sources from the same state.
  std::vector<double> z_ideal;
  for (int k = 0; k < 5000; ++k) {
    z_ideal.push_back(sim.q()[2]);
    pd.torques(sim, jq, jv, tau);
    sim.step(tau);
  }
  sim.set_state(q0, v0);
  pd.torques(sim, jq, jv, tau);

  VsaStandingGraph graph(sim, pd, q0, v0, tau);
  const dynamics::Model& m = sim.model();
  dynamics::Data d(m);
  std::vector<int> corners;
  for (const char* sole : {"r_sole", "l_sole"})
    for (const char* c : {"_front_left", "_front_right", "_back_left", "_back_right"})
      corners.push_back(m.frame_id(std::string(sole) + c));
  auto corner_positions = [&](const VectorXd& q) {
    dynamics::forward_kinematics(m, d, q);
    std::vector<Eigen::Vector3d> p;
    for (int f : corners) p.push_back(dynamics::update_frame_placement(m, d, f).p);
    return p;
  };
  const auto corners0 = corner_positions(q0);

  const int ticks = 5000;  // 0.5 s at 10 kHz
  double sq_error = 0.0, sq_ref = 0.0, z_min = q0[2], z_max = q0[2], z_gap = 0.0, cone = 0.0;
  VectorXd joint_sq(VectorXd::Zero(na)), joint_peak(VectorXd::Zero(na));
  int mpc_faults = 0, array_faults = 0, limit_ticks = 0;
  for (int k = 0; k < ticks; ++k) {
    // The values of tick k (computed now, then used by the tick itself).
    const VectorXd tau_vsa = graph.read<VectorXd>("vsa.tau");
    const VectorXd tau_ref = graph.read<VectorXd>("tau_ref.out");
    const VectorXd q = graph.read<VectorXd>("robot.q");
    const VectorXd f = graph.read<VectorXd>("robot.point_forces");
    for (int i = 0; i < na; ++i) mpc_faults += graph.read<bool>("mpc_" + std::to_string(i) + ".fault");
    array_faults += graph.read<bool>("vsa.fault");
    limit_ticks += graph.read<bool>("vsa.limit_violated");
    const VectorXd e = tau_vsa - tau_ref;
    sq_error += e.squaredNorm();
    sq_ref += tau_ref.squaredNorm();
    joint_sq += e.cwiseAbs2();
    joint_peak = joint_peak.cwiseMax(e.cwiseAbs());
    z_min = std::min(z_min, q[2]);
    z_max = std::max(z_max, q[2]);
    z_gap = std::max(z_gap, std::abs(q[2] - z_ideal[static_cast<std::size_t>(k)]));
    for (int c = 0; c < 8; ++c)
      if (f[3 * c + 2] > 0) cone = std::max(cone, f.segment<2>(3 * c).norm() / f[3 * c + 2]);
    graph.g.step();
    ASSERT_FALSE(graph.read<bool>("robot.diverged")) << "tick " << k;
  }
  const auto corners_end = corner_positions(graph.read<VectorXd>("robot.q"));
  double slide = 0.0;
  for (std::size_t c = 0; c < corners.size(); ++c)
    slide = std::max(slide, (corners_end[c] - corners0[c]).head<2>().norm());
  const double rms = std::sqrt(sq_error / (ticks * na)), rms_ref = std::sqrt(sq_ref / (ticks * na));
  Eigen::Index worst = 0;
  joint_sq.maxCoeff(&worst);
  std::printf("    0.5 s on VSAs: waist z in [%.5f, %.5f] m (start %.5f), at most %.2e m from the torque-source run; "
              "corners slid %.2e m, max |f_t|/f_n %.4f\n", z_min, z_max, q0[2], z_gap, slide, cone);
  std::printf("    torque tracking: RMS %.4f N m over all joints and ticks (references: RMS %.2f N m); worst joint "
              "%d (%s): RMS %.4f, peak %.4f N m\n", rms, rms_ref, static_cast<int>(worst),
              m.bodies[m.dof_body[sim.actuated_dofs()[worst]]].joint_name.c_str(), std::sqrt(joint_sq[worst] / ticks),
              joint_peak[worst]);
  std::printf("    faults: MPC %d, array %d, limit ticks %d\n", mpc_faults, array_faults, limit_ticks);
  // Standing on the VSAs is standing on torque sources up to the torque errors: a 1 N m
  // error on each of a leg's three pitch joints against Kp = 3000 N m/rad bends each by
  // 0.33 mrad, which moves the waist (0.3 m links) by well under 0.3 mm; the band is
  // that, around the ideal run (which itself moves by 0.1 mm as the sway settles).
  EXPECT_LT(z_gap, 3e-4);
  EXPECT_GT(z_min, q0[2] - 1e-3);
  EXPECT_LT(z_max, q0[2] + 1e-3);
  // Feet: every loaded corner inside the friction cone (mu = 0.8: sticking, not sliding),
  // and no corner moved more than the anchor springs' elastic stretch at the cone
  // (mu f_n / k_t ~ 0.3 mm; the simulation tests' standing bound 0.1 mm).
  EXPECT_LT(cone, 0.8);
  EXPECT_LT(slide, 1e-4);
  // Tracking: quasi-static references, so 1 % of the largest static torque (knees, 29 N m)
  // per joint, and a tenth of a N m over all joints.
  EXPECT_LT(std::sqrt(joint_sq[worst] / ticks), 0.3);
  EXPECT_LT(rms, 0.1);
  EXPECT_EQ(mpc_faults, 0);
  EXPECT_EQ(array_faults, 0);
  EXPECT_EQ(limit_ticks, 0);
}

TEST(VsaActuatorArrayEntity, TheGraphIsTheMathLoopSpringThenRobotThenMotors) {
  // The order the header promises: at tick t the robot integrates under
  // tau(theta1(t) - q(t), x2(t)) while the motors integrate the commands of tick t. The
  // C++ loop written that way and the graph agree to rounding, from rest at torque,
  // under constant motor commands (no MPC: the springs alone hold the robot for 50 ms).
  WholeBodySimulator sim = simulation::test::humanoid_simulator();
  const VectorXd q_half = simulation::test::half_sitting(sim.model());
  sim.set_state(q_half, VectorXd::Zero(sim.nv()));
  const int na = sim.na();
  const dynamics::Model& m = sim.model();
  std::string models;
  std::vector<std::unique_ptr<ActuatorModel>> owned;
  for (int a = 0; a < na; ++a) {
    const std::string name = actuator_for(m.bodies[m.dof_body[sim.actuated_dofs()[a]]].joint_name);
    models += name + " ";
    if (name == "MACCEPA") owned.push_back(std::make_unique<MaccepaModel>());
    else owned.push_back(std::make_unique<AwasModel>());
  }
  ActuatorArray array(std::move(owned), 1e-4);
  VectorXd jq(na), jv(na), u(2 * na), tau_rest(na);
  for (int a = 0; a < na; ++a) {
    tau_rest[a] = 2.0 * std::sin(a);  // any torques within reach
    u[2 * a] = 50.0 * std::cos(3.0 * a);
    u[2 * a + 1] = 0.5 * std::sin(5.0 * a);
  }
  sim.joint_positions(jq);
  array.rest_at_torque(tau_rest, jq);

  sotvsa::PluginLoader::instance().load("simulation");
  sotvsa::PluginLoader::instance().load("vsa");
  sotvsa::Graph g;
  g.create("WholeBodySimulator", "robot").set_parameter("urdf", Value(simulation::test::humanoid_path()));
  auto& vsa = add_actuators(g, models, tau_rest);
  for (int a = 0; a < na; ++a)
    g.set_constant(g.signal("vsa.motor_accel_" + std::to_string(a)), Value(VectorXd(u.segment<2>(2 * a))));
  g.add_sink(g.signal("robot.q"));
  g.add_sink(g.signal("vsa.tau"));
  double worst_tau = 0.0;
  for (int k = 0; k < 500; ++k) {
    sim.joint_positions(jq);
    sim.joint_velocities(jv);
    array.evaluate(jq, jv);
    worst_tau = std::max(worst_tau,
                         (std::get<VectorXd>(g.signal("vsa.tau").value_at(g.now())) - array.torque()).lpNorm<Eigen::Infinity>());
    sim.step(array.torque());
    array.step(u);
    g.step();
  }
  const VectorXd q = std::get<VectorXd>(g.signal("robot.q").value_at(g.now()));
  std::printf("    graph vs C++ loop over 50 ms: |q - q_cpp| %.1e, |tau - tau_cpp| %.1e N m; the robot moved %.1e\n",
              (q - sim.q()).lpNorm<Eigen::Infinity>(), worst_tau, (sim.q() - q_half).lpNorm<Eigen::Infinity>());
  EXPECT_GT((sim.q() - q_half).lpNorm<Eigen::Infinity>(), 1e-4) << "the commands must move the robot";
  EXPECT_LT((q - sim.q()).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_LT(worst_tau, 1e-9);
  // torque_lower/upper: the reach within reach_horizon of each joint's state (reachable_torque)
  vsa.set_parameter("reach_horizon", Value(3e-3));
  sim.joint_positions(jq);
  sim.joint_velocities(jv);
  array.evaluate(jq, jv);
  const VectorXd lo = std::get<VectorXd>(g.signal("vsa.torque_lower").value_at(g.now()));
  const VectorXd hi = std::get<VectorXd>(g.signal("vsa.torque_upper").value_at(g.now()));
  // both ends from one computation in the tick
  EXPECT_EQ(std::get<std::int64_t>(g.signal("vsa.reach").value_at(g.now())), 1);
  for (int a = 0; a < na; ++a) {
    const TorqueRange r = reachable_torque(array.model(a), array.spring_state().col(a), jv[a], 3e-3);
    EXPECT_NEAR(lo[a], r.lower, 1e-9) << "joint " << a;
    EXPECT_NEAR(hi[a], r.upper, 1e-9) << "joint " << a;
    EXPECT_LT(lo[a], array.torque()[a] + 1e-9);
    EXPECT_GT(hi[a], lo[a]);
  }
}

TEST(VsaActuatorArrayEntity, ASteadyTickOfTheWholeLoopAllocatesNothing) {
  WholeBodySimulator sim = simulation::test::humanoid_simulator();
  const VectorXd q_half = simulation::test::half_sitting(sim.model());
  const JointPd pd = vsa_joint_pd(sim, q_half);
  VsaStandingGraph graph(sim, pd, q_half, VectorXd::Zero(sim.nv()), VectorXd::Zero(sim.na()));
  graph.g.add_sink(graph.g.signal("vsa.x"));
  graph.g.add_sink(graph.g.signal("vsa.stiffness"));
  graph.g.add_sink(graph.g.signal("vsa.torque_lower"));
  graph.g.add_sink(graph.g.signal("vsa.torque_upper"));
  graph.g.run(200);  // warm-up: first computations size the outputs
  EXPECT_EQ(sotvsa::test::allocations_during([&] { for (int i = 0; i < 200; ++i) graph.g.step(); }), 0);
}

TEST(VsaActuatorArrayEntity, ItsSignalsAreSizedByTheModelsAndBadSettingsAreRefused) {
  sotvsa::PluginLoader::instance().load("vsa");
  sotvsa::Graph g;
  auto& array = g.create("VsaActuatorArray", "vsa");
  array.set_parameter("models", Value(std::string("AwAS MACCEPA SEA")));
  EXPECT_NE(array.find_signal("motor_accel_2"), nullptr);
  EXPECT_NE(array.find_signal("x_2"), nullptr);
  EXPECT_EQ(array.find_signal("x_3"), nullptr);
  EXPECT_EQ(std::get<VectorXd>(g.signal("vsa.x").value_at(0)).size(), 12);
  const VectorXd x1 = std::get<VectorXd>(*array.call("rest_at_torque", {Value(VectorXd(VectorXd::Constant(3, 5.0)))}));
  EXPECT_NEAR(std::get<VectorXd>(g.signal("vsa.tau").value_at(0))[1], 5.0, 1e-9);
  EXPECT_EQ(std::get<VectorXd>(g.signal("vsa.x_1").value_at(0))[0], x1[1]);
  auto refused = [&](auto&& action, const char* must_name) {
    try {
      action();
      ADD_FAILURE() << "expected a refusal naming " << must_name;
    } catch (const sotvsa::Error& e) {
      EXPECT_NE(std::string(e.what()).find(must_name), std::string::npos) << e.what();
    }
  };
  refused([&] { array.set_parameter("models", Value(std::string("AwAS AwAS"))); }, "3 joints");
  refused([&] { array.set_parameter("models", Value(std::string("AwAS Awas SEA"))); }, "Awas");
  refused([&] { array.call("rest_at_torque", {Value(VectorXd(VectorXd::Constant(3, 1e4)))}); }, "joint 0");
  refused([&] { array.call("model_parameter", {Value(std::int64_t{3}), Value(std::string("k")), Value(1.0)}); },
          "no joint 3");
  EXPECT_EQ(std::get<std::string>(array.get_parameter("models")), "AwAS MACCEPA SEA") << "a refused setting is undone";
  array.call("model_parameter", {Value(std::int64_t{2}), Value(std::string("k")), Value(600.0)});
  array.call("rest_at_torque", {Value(VectorXd(VectorXd::Constant(3, 6.0)))});
  EXPECT_NEAR(std::get<VectorXd>(g.signal("vsa.x_2").value_at(0))[0], 6.0 / 600.0, 1e-12) << "SEA: x1 = tau / k";
}

TEST(VsaActuatorArrayEntity, TheMotorsFollowTheGraphsDt) {
  // One tick of a constant acceleration a from rest moves motor 1 by a dt^2 / 2: with
  // the graph's dt changed after configuration, the array steps with the new dt.
  sotvsa::PluginLoader::instance().load("vsa");
  sotvsa::Graph g;
  auto& array = g.create("VsaActuatorArray", "vsa");
  array.set_parameter("models", Value(std::string("SEA")));
  g.set_dt(2e-4);
  g.set_constant(g.signal("vsa.motor_accel_0"), Value(VectorXd(Eigen::Vector2d(100.0, 0.0))));
  g.add_sink(g.signal("vsa.x"));
  g.run(1);
  const VectorXd x = std::get<VectorXd>(g.signal("vsa.x").value_at(g.now()));
  EXPECT_NEAR(x[0], 0.5 * 100.0 * 2e-4 * 2e-4, 1e-15);
  EXPECT_NEAR(x[2], 100.0 * 2e-4, 1e-15);
}

}  // namespace
}  // namespace sotvsa::vsa
