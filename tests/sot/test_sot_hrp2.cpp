// The whole-body torque stage on the HRP-2-sized model in half-sitting on both feet:
// CoM acceleration (level 1), chest orientation (level 2), posture (level 3). The torque
// from the solver, put through an independent constrained forward dynamics (the KKT
// system with both soles rigidly held), must give the requested CoM acceleration, the
// chest's, zero sole accelerations, and ground reactions that balance Newton's law for
// the whole robot, sum f = m (c_dd - g), with both feet pushing (f_z > 0).
// Tolerances relative to 1 + |G| |tau| (doc sec. 4): |tau| is O(1e2) N m here, so 1e-9 is
// far above rounding through M's condition (~1e5) and far below any modelling error.
#include "hrp2_standing.hpp"
#include "random_systems.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace sotvsa::sot::test {
namespace {

struct Case {
  const char* name;
  Metric metric;
  double v_scale;
};

class Hrp2Standing2Feet : public ::testing::TestWithParam<Case> {};

TEST_P(Hrp2Standing2Feet, TheTorqueRealisesTheCoMAndChestTasksWithTheFeetStill) {
  const Case c = GetParam();
  Hrp2Standing robot;
  std::mt19937 rng(42);
  robot.v = random_vector(robot.nv, rng, c.v_scale);
  robot.update();
  HierarchySettings hs;
  hs.metric = c.metric;
  WholeBodyInverseDynamics id(robot.nv, robot.na, 12, {3, 3, robot.na}, hs);
  const Eigen::Vector3d com_dd(0.2, -0.1, 0.5);
  const Eigen::Matrix3d R_ref = exp_so3(Eigen::Vector3d(0.0, 0.05, 0.02)) * robot.R_chest;
  robot.fill_tasks(id, com_dd, R_ref);
  ASSERT_TRUE(id.solve(robot.M, robot.b, robot.Js, robot.as));

  const Kkt fd = kkt_forward_dynamics(robot.M, robot.b, robot.Js, robot.as, id.tau());
  const double s0 = 1 + id.hierarchy().level(0).G.norm() * id.tau().norm();
  const double s1 = 1 + id.hierarchy().level(1).G.norm() * id.tau().norm();
  const double com_err = (robot.Jcom * fd.qdd + robot.com_drift - com_dd).norm() / s0;
  const double chest_err = (robot.Jchest * fd.qdd + robot.chest_drift - id.task(1).ddx_ref).norm() / s1;
  const double feet_err = (robot.Js * fd.qdd + robot.as).norm() / s0;
  EXPECT_LT(com_err, 1e-9);
  EXPECT_LT(chest_err, 1e-9);
  EXPECT_LT(feet_err, 1e-9);
  // Newton for the whole robot: the soles' forces (world axes) sum to m (c_dd - g).
  const double m = robot.model.total_mass;
  const Eigen::Vector3d total = fd.f.segment<3>(0) + fd.f.segment<3>(6);
  const Eigen::Vector3d expected = m * (com_dd - robot.model.gravity);
  const double newton_err = (total - expected).norm() / (m * 9.81);
  EXPECT_LT(newton_err, 1e-9);
  EXPECT_GT(fd.f(2), 0.1 * m * 9.81);
  EXPECT_GT(fd.f(8), 0.1 * m * 9.81);
  // two 6-D feet: f is unique, and the solver's monitoring output is it
  EXPECT_LT((id.contact_force() - fd.f).norm() / (m * 9.81), 1e-9);
  // the posture, last, is only partly met (it asks for zero motion and conflicts)
  EXPECT_GT(id.residual_norm(2), 1e-3);
  std::printf("%s: CoM %.1e, chest %.1e, feet %.1e, Newton %.1e (relative); f_z = %.1f + %.1f N = m (g + %.2f); |tau| = %.1f N m\n",
              c.name, com_err, chest_err, feet_err, newton_err, fd.f(2), fd.f(8), com_dd.z(), id.tau().norm());
}

INSTANTIATE_TEST_SUITE_P(
    Cases, Hrp2Standing2Feet,
    ::testing::Values(Case{"MoorePenroseAtRest", Metric::moore_penrose, 0.0},
                      Case{"SupportConsistentAtRest", Metric::support_consistent, 0.0},
                      Case{"MoorePenroseMoving", Metric::moore_penrose, 0.3},
                      Case{"SupportConsistentMoving", Metric::support_consistent, 0.3}),
    [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

// At rest with zero CoM and chest acceleration and the posture at its reference, the
// torque holds the robot still: qdd = 0, and it is the gravity torque of the joints when
// the contact forces are the solver's (S^T tau + J_S^T f = b).
TEST(Hrp2Standing, StandingStillNeedsTheTorqueThatHoldsTheRobotUpAndNoAcceleration) {
  Hrp2Standing robot;
  robot.update();
  WholeBodyInverseDynamics id(robot.nv, robot.na, 12, {3, 3, robot.na});
  robot.fill_tasks(id, Eigen::Vector3d::Zero(), robot.R_chest);
  ASSERT_TRUE(id.solve(robot.M, robot.b, robot.Js, robot.as));
  const Kkt fd = kkt_forward_dynamics(robot.M, robot.b, robot.Js, robot.as, id.tau());
  const double scale = 1 + id.hierarchy().level(2).G.norm() * id.tau().norm();
  EXPECT_LT(fd.qdd.norm() / scale, 1e-9);
  EXPECT_LT(id.residual_norm(2) / scale, 1e-9);
  Eigen::VectorXd gen = robot.Js.transpose() * fd.f;
  gen.tail(robot.na) += id.tau();
  EXPECT_LT((gen - robot.b).norm() / (1 + robot.b.norm()), 1e-9);
  EXPECT_NEAR(fd.f(2) + fd.f(8), robot.model.total_mass * 9.81, 1e-6 * robot.model.total_mass * 9.81);
}

}  // namespace
}  // namespace sotvsa::sot::test
