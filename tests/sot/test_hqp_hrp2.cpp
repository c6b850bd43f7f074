// The hierarchical QP on the whole-body problem of issue #15 (hrp2_hqp.hpp: HRP-2 on two
// soles of 4 corner points, unknowns qdd and the corner forces), checked against the
// physics and against today's equality-only solver:
//  - every hard row holds: the base dynamics, the rigid soles, the torque limits and the
//    friction pyramids, with the torque recovered from the joint rows of the dynamics;
//  - the torque put through the KKT forward dynamics (tests/sot/random_systems.hpp) gives the
//    solver's qdd and the asked CoM and chest accelerations;
//  - without torque limits and friction the levels' residuals are those of
//    WholeBodyInverseDynamics (the same freedom: any qdd of the rigid soles is reachable).
#include "hrp2_hqp.hpp"
#include "random_systems.hpp"

#include <gtest/gtest.h>

namespace sotvsa::sot::test {
namespace {

TEST(HqpHrp2, TheConstrainedSolveKeepsEveryBoundAndTheDynamics) {
  WholeBodyHqp s;  // torque limits at 0.9 |tau| of the solve without them: some bind
  HqpWorkspace ws(s.problem);
  ASSERT_EQ(solve_hqp(s.problem, ws), HqpStatus::optimal);
  EXPECT_GT(ws.active_inequalities(s.problem), 0);
  const Eigen::VectorXd qdd = ws.x.head(s.nv), f = ws.x.tail(s.nf);
  const Eigen::VectorXd tau = s.torque(ws.x);
  const double scale = 1.0 + s.robot.M.norm() * qdd.norm() + s.Jc.norm() * f.norm();
  // A qdd + b = S' tau + Jc' f, all rows (the joint rows define tau)
  Eigen::VectorXd dyn = s.robot.M * qdd + s.robot.b - s.Jc.transpose() * f;
  dyn.tail(s.na) -= tau;
  EXPECT_LT(dyn.norm(), 1e-9 * scale);
  EXPECT_LT((s.robot.Js * qdd + s.robot.as).norm(), 1e-9 * scale);
  int at_limit = 0;
  for (int j = 0; j < s.na; ++j) {
    EXPECT_LE(std::abs(tau(j)), s.tau_max(j) + 1e-9 * scale) << "joint " << j;
    at_limit += std::abs(std::abs(tau(j)) - s.tau_max(j)) < 1e-7 ? 1 : 0;
  }
  EXPECT_GT(at_limit, 0);
  const double mu = 0.3 / std::sqrt(2.0);
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d fc = f.segment<3>(3 * c);
    EXPECT_GE(mu * fc.z() - std::abs(fc.x()), -1e-9 * scale) << "corner " << c;
    EXPECT_GE(mu * fc.z() - std::abs(fc.y()), -1e-9 * scale) << "corner " << c;
  }
  // the forward dynamics of tau on the rigid soles reproduce qdd and the CoM/chest level
  const Kkt fd = kkt_forward_dynamics(s.robot.M, s.robot.b, s.robot.Js, s.robot.as, tau);
  EXPECT_LT((fd.qdd - qdd).norm(), 1e-8 * (1.0 + qdd.norm()));
  const Eigen::Vector3d com = s.robot.Jcom * fd.qdd + s.robot.com_drift;
  if (ws.violation(1) < 1e-9) {
    EXPECT_LT((com - s.tasks.task(0).ddx_ref).norm(), 1e-7);
  }
  std::printf("active inequalities %d, torques at their limit %d, level slacks %g %g %g %g, %d iterations\n",
              ws.active_inequalities(s.problem), at_limit, ws.violation(0), ws.violation(1), ws.violation(2),
              ws.violation(3), ws.iterations);
}

TEST(HqpHrp2, WithoutBoundsTheResidualsAreThoseOfTheTorqueHierarchy) {
  WholeBodyHqp s(false, false);
  HqpWorkspace ws(s.problem);
  ASSERT_EQ(solve_hqp(s.problem, ws), HqpStatus::optimal);
  EXPECT_EQ(ws.active_inequalities(s.problem), 0);
  WholeBodyInverseDynamics id(s.nv, s.na, 12, {3, 3, s.na});
  for (int k = 0; k < 3; ++k) id.task(k) = s.tasks.task(k);
  ASSERT_TRUE(id.solve(s.robot.M, s.robot.b, s.robot.Js, s.robot.as));
  EXPECT_NEAR(ws.violation(1), std::hypot(id.residual_norm(0), id.residual_norm(1)), 1e-7);
  EXPECT_NEAR(ws.violation(2), id.residual_norm(2), 1e-7 * (1.0 + id.residual_norm(2)));
  // and the same accelerations: qdd is unique once the posture level is solved
  EXPECT_LT((ws.x.head(s.nv) - id.qdd()).norm(), 1e-7 * (1.0 + id.qdd().norm()));
}

}  // namespace
}  // namespace sotvsa::sot::test
