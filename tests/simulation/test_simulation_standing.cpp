// Standing: the humanoid dropped from 1 cm onto the ground, its joints held at
// half-sitting by a PD (humanoid.hpp), must come to rest on its feet with the ground
// carrying its weight, the centre of pressure inside the support polygon (and under the
// CoM, as static equilibrium demands) and the feet not sliding.
//
// The PD's slowest stance mode (the body swaying on its joint springs, ~1 Hz) is lightly
// damped, so the run lasts 3 s (30000 steps, about half a second of CPU).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "humanoid.hpp"

namespace sotvsa::simulation::test {
namespace {

constexpr double kG = 9.81;

struct StandingRun {
  WholeBodySimulator sim = humanoid_simulator();
  double mass = 0;
  double min_normal_force = 1e300;  // over every step and touching point
  double worst_cone_ratio = 0;      // max |f_t| / (mu f_n)
  double peak_kinetic_energy = 0;
  int slipping_point_steps = 0;     // (point, step) pairs in slip
  int first_contact_step = -1;
  Eigen::Vector3d sole_at_touchdown[2];
  Eigen::Vector3d com_velocity_before_end = Eigen::Vector3d::Zero();  // 0.1 s before the end

  StandingRun() {
    const Eigen::VectorXd q0 = half_sitting(sim.model(), 0.01);
    sim.set_state(q0, Eigen::VectorXd::Zero(sim.nv()));
    mass = sim.model().total_mass;
    JointPd pd(sim, q0);
    Eigen::VectorXd jq(sim.na()), jv(sim.na()), tau(sim.na());
    const int steps = 30000;
    for (int s = 0; s < steps; ++s) {
      pd.torques(sim, jq, jv, tau);
      sim.step(tau);
      bool touching = false;
      for (int i = 0; i < sim.npoints(); ++i) {
        if (sim.point_mode(i) == ContactMode::separated) continue;
        touching = true;
        const Eigen::Vector3d& f = sim.point_force(i);
        min_normal_force = std::min(min_normal_force, f.z());
        worst_cone_ratio = std::max(worst_cone_ratio, f.head<2>().norm() / (sim.settings().contact.friction * f.z()));
        if (sim.point_mode(i) == ContactMode::slip) ++slipping_point_steps;
      }
      if (touching && first_contact_step < 0) {
        first_contact_step = s;
        for (int k = 0; k < 2; ++k) sole_at_touchdown[k] = sole_position(k);
      }
      if (s % 100 == 0) peak_kinetic_energy = std::max(peak_kinetic_energy, sim.monitors().kinetic_energy);
      if (s == steps - 1001) com_velocity_before_end = sim.monitors().com_velocity;
    }
  }
  // The mean of a foot's four corner positions (at the start of the last step).
  Eigen::Vector3d sole_position(int foot) const {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    int n = 0;
    for (int i = 0; i < sim.npoints(); ++i)
      if (sim.point_foot(i) == foot) {
        c += sim.point_position(i);
        ++n;
      }
    return c / n;
  }
  double total_vertical_force() const { return sim.foot_wrench(0)[2] + sim.foot_wrench(1)[2]; }
};

StandingRun& run() {
  static StandingRun r;  // one simulation shared by the checks below
  return r;
}

TEST(Standing, TheRobotDroppedFromOneCentimetreComesToRest) {
  StandingRun& r = run();
  ASSERT_EQ(r.sim.status(), SimulationStatus::ok) << to_string(r.sim.status());
  EXPECT_GE(r.first_contact_step, 400) << "a 1 cm fall lasts sqrt(2 * 0.01 / g) = 45 ms";
  EXPECT_LE(r.first_contact_step, 500);
  const double vmax = r.sim.v().lpNorm<Eigen::Infinity>();
  SimulationMonitors m = r.sim.monitors();
  std::printf("    after 3 s: |v|_inf %.2e, CoM speed %.2e m/s, kinetic energy %.2e J (peak %.3f J)\n", vmax,
              m.com_velocity.norm(), m.kinetic_energy, r.peak_kinetic_energy);
  // At rest: every joint and the root slower than 1 mrad/s (1 mm/s), and the kinetic
  // energy below 1e-4 of what the fall brought (m g 1 cm = 5.7 J).
  EXPECT_LT(vmax, 1e-3);
  EXPECT_LT(m.kinetic_energy, 1e-4 * r.peak_kinetic_energy);
  EXPECT_NEAR(r.sim.q()[2], half_sitting(r.sim.model())[2], 0.02) << "still standing, not fallen";
}

TEST(Standing, TheGroundCarriesTheWeight) {
  StandingRun& r = run();
  const double weight = r.mass * kG;
  // The momentum balance: sum f_z - m g = m a_z. The CoM's vertical acceleration over the
  // last 0.1 s is the independent measure of how far from static the robot still is.
  SimulationMonitors m = r.sim.monitors();
  const double az = (m.com_velocity.z() - r.com_velocity_before_end.z()) / 0.1;
  const double fz = r.total_vertical_force();
  std::printf("    sum f_z %.4f N, m g %.4f N, residual CoM a_z %.2e m/s^2\n", fz, weight, az);
  // At rest (|v| < 1e-3, the slowest mode ~1 Hz) the CoM acceleration is below 0.01 m/s^2:
  // the ground must carry m g to within m * 0.01 = 0.58 N (1e-3 of the weight).
  EXPECT_LT(std::abs(az), 0.01);
  EXPECT_NEAR(fz, weight, 1e-3 * weight);
  // Each foot carries a share (the posture is symmetric): neither is unloaded.
  EXPECT_GT(r.sim.foot_wrench(0)[2], 0.4 * weight);
  EXPECT_GT(r.sim.foot_wrench(1)[2], 0.4 * weight);
}

TEST(Standing, RestPenetrationIsTheWeightOverTheStiffness) {
  // At rest the Hunt-Crossley force is k delta at every point, so sum delta = m g / k
  // (0.36 mm per corner on average), whatever the distribution between corners.
  StandingRun& r = run();
  const double k = r.sim.settings().contact.stiffness;
  double sum_delta = 0;
  for (int i = 0; i < r.sim.npoints(); ++i) sum_delta += std::max(0.0, -r.sim.point_position(i).z());
  const double expected = r.mass * kG / k;
  std::printf("    mean corner penetration %.4f mm (m g / (8 k) = %.4f mm)\n", 1e3 * sum_delta / 8, 1e3 * expected / 8);
  EXPECT_NEAR(sum_delta, expected, 2e-3 * expected);
}

TEST(Standing, TheCentreOfPressureIsInsideTheSupportPolygonAndUnderTheCom) {
  StandingRun& r = run();
  // Each foot's CoP lies within the box of its corners (the flat sole rectangle).
  Eigen::Vector3d net = Eigen::Vector3d::Zero();
  double fz = 0;
  for (int f = 0; f < 2; ++f) {
    Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
    for (int i = 0; i < r.sim.npoints(); ++i)
      if (r.sim.point_foot(i) == f) {
        lo = lo.cwiseMin(r.sim.point_position(i).head<2>());
        hi = hi.cwiseMax(r.sim.point_position(i).head<2>());
      }
    const Eigen::Vector3d cop = r.sim.foot_cop(f);
    std::printf("    foot %d CoP (%.4f, %.4f), sole x [%.4f, %.4f] y [%.4f, %.4f]\n", f, cop.x(), cop.y(), lo.x(),
                hi.x(), lo.y(), hi.y());
    EXPECT_TRUE(r.sim.foot_in_contact(f));
    EXPECT_GT(cop.x(), lo.x());
    EXPECT_LT(cop.x(), hi.x());
    EXPECT_GT(cop.y(), lo.y());
    EXPECT_LT(cop.y(), hi.y());
    net += r.sim.foot_wrench(f)[2] * cop;
    fz += r.sim.foot_wrench(f)[2];
  }
  net /= fz;
  // Static equilibrium: the net CoP is the CoM's ground projection, up to the CoM height
  // times the residual horizontal acceleration over g (0.82 m * 1e-3 m/s^2 / g ~ 0.1 mm).
  const SimulationMonitors& m = r.sim.monitors();
  std::printf("    net CoP (%.5f, %.5f), CoM (%.5f, %.5f)\n", net.x(), net.y(), m.com.x(), m.com.y());
  EXPECT_LT((net.head<2>() - m.com.head<2>()).norm(), 5e-4);
}

TEST(Standing, TheFeetDoNotSlide) {
  StandingRun& r = run();
  // With the anchor springs a sticking foot moves only by the springs' deflection,
  // |f_t| / k_t per point: below 0.1 mm for the tangential loads of this landing.
  for (int f = 0; f < 2; ++f) {
    const double moved = (r.sole_position(f) - r.sole_at_touchdown[f]).head<2>().norm();
    std::printf("    foot %d moved %.2e m in the plane since touchdown\n", f, moved);
    EXPECT_LT(moved, 1e-4);
  }
  std::printf("    (point, step) pairs in slip: %d\n", r.slipping_point_steps);
  for (int i = 0; i < r.sim.npoints(); ++i) EXPECT_EQ(r.sim.point_mode(i), ContactMode::stick) << r.sim.point_frame(i);
}

TEST(Standing, TheGroundOnlyPushesAndFrictionStaysInTheCone) {
  StandingRun& r = run();
  std::printf("    smallest normal force of a touching point %.3e N, worst |f_t| / (mu f_n) %.6f\n", r.min_normal_force,
              r.worst_cone_ratio);
  EXPECT_GE(r.min_normal_force, 0.0);
  // Sticking points are held in the cone exactly; slipping ones take mu times the normal
  // force at the start of the step, which the implicit step changes by O(h).
  EXPECT_LE(r.worst_cone_ratio, 1.0 + 1e-3);
}

// The whole-body jump's landing (robot.md: a 0.10 m jump leaves and lands at 1.40 m/s),
// with the legs held stiff by the same PD: the simulation stays finite, the ground only
// pushes, the robot ends standing, and the impulse of the reported ground forces is the
// momentum the robot lost (the forces reported are those the step applied).
TEST(Standing, TheJumpsLandingAtOnePointFourMetresPerSecondIsAbsorbed) {
  WholeBodySimulator sim = humanoid_simulator();
  const Eigen::VectorXd q0 = half_sitting(sim.model());
  Eigen::VectorXd q = q0, v = Eigen::VectorXd::Zero(sim.nv());
  q[2] += 1e-4;  // just above the ground
  v[2] = -std::sqrt(2 * kG * 0.10);
  sim.set_state(q, v);
  JointPd pd(sim, q0);
  Eigen::VectorXd jq(sim.na()), jv(sim.na()), tau(sim.na());
  const double mass = sim.model().total_mass, h = sim.settings().dt;
  const double vz0 = sim.monitors().com_velocity.z();
  double impulse = 0, peak = 0, min_fz = 1e300;
  for (int s = 0; s < 20000; ++s) {  // 2 s
    pd.torques(sim, jq, jv, tau);
    sim.step(tau);
    const double fz = sim.foot_wrench(0)[2] + sim.foot_wrench(1)[2];
    impulse += (fz - mass * kG) * h;
    peak = std::max(peak, fz);
    for (int i = 0; i < sim.npoints(); ++i)
      if (sim.point_mode(i) != ContactMode::separated) min_fz = std::min(min_fz, sim.point_force(i).z());
  }
  ASSERT_EQ(sim.status(), SimulationStatus::ok);
  const double dp = mass * (sim.monitors().com_velocity.z() - vz0);
  std::printf("    peak ground force %.0f N (%.0f x the weight: stiff legs), impulse %.4f N s, m dv_com %.4f N s\n", peak,
              peak / (mass * kG), impulse, dp);
  EXPECT_GE(min_fz, 0.0);
  EXPECT_NEAR(sim.q()[2], q0[2], 0.02) << "standing after the landing";
  EXPECT_LT(sim.v().lpNorm<Eigen::Infinity>(), 0.05);
  // First order in h like the free-flight momentum (5.5e-3 kg m/s there): 1e-3 of the
  // 81 N s that the landing takes out.
  EXPECT_NEAR(impulse, dp, 1e-3 * std::abs(dp));
}

}  // namespace
}  // namespace sotvsa::simulation::test
