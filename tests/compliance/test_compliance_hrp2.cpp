// The real model: HRP-2 (scripts/models/hrp2_vsa.urdf, 30 joints) in half-sitting on its
// right foot, the paper's foot reference gamma*_foot (compliance.md sec. 7) for the left
// sole. Checked against the KKT statics of the full floating-base Jacobians.
#include "compliance_references.hpp"

#include "compliance/math/compliance_solver.hpp"

#include "dynamics/math/data.hpp"
#include "dynamics/math/jacobian.hpp"
#include "dynamics/math/model.hpp"
#include "dynamics/math/urdf.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace {

using namespace compliance_test;
using namespace sotvsa::compliance;
namespace dyn = sotvsa::dynamics;

const std::string kUrdf = std::string(SOTVSA_SOURCE_DIR) + "/scripts/models/hrp2_vsa.urdf";

// HRP-2 in half-sitting: the right sole's Jacobian (the support), the left sole's (the
// task), both (v, w) in world axes at the sole; the soles are level in half-sitting, so
// this is the foot frame of sec. 7 up to the yaw, which the diagonal reference ignores.
// gamma_foot is the paper's reference, diag(0, 0, 1/2000, 1/40000, 1/40000, 0).
struct RightFootStance {
  int nv = 0, na = 0;
  MatrixXd JS, J, gamma_foot;
  RightFootStance() {
    const dyn::Model model = dyn::load_urdf(kUrdf);
    dyn::Data data(model);
    const VectorXd q = dyn::load_urdf_posture(kUrdf, model, "half_sitting");
    dyn::compute_joint_jacobians(model, data, q);
    nv = model.nv;
    na = nv - 6;
    JS = MatrixXd::Zero(6, nv);
    J = MatrixXd::Zero(6, nv);
    dyn::frame_jacobian(model, data, model.frame_id("r_sole"), dyn::ReferenceFrame::local_world_aligned, JS);
    dyn::frame_jacobian(model, data, model.frame_id("l_sole"), dyn::ReferenceFrame::local_world_aligned, J);
    VectorXd d(6);
    d << 0, 0, 1.0 / 2000, 1.0 / 40000, 1.0 / 40000, 0;
    gamma_foot = d.asDiagonal();
  }
};

TEST(Hrp2, FootReferenceOnTheRightFoot) {
  const RightFootStance stance;
  const int nv = stance.nv, na = stance.na;
  const MatrixXd &JS = stance.JS, &J = stance.J, &gamma_foot = stance.gamma_foot;

  ComplianceSolver solver(nv, na, 6, {TaskVech(6, six_d_scaling(0.2), MatrixXd::Ones(6, 6))});
  solver.set_stiffness_range(VectorXd::Constant(na, 20.0), VectorXd::Constant(na, 2e4));
  const VectorXd ref = 0.5 * (solver.lower_bound() + solver.upper_bound());
  ASSERT_EQ(solver.solve(JS, {&J}, {&gamma_foot}), ComplianceStatus::ok);
  ASSERT_EQ(solver.support_kind(), SupportKind::isostatic);
  const VectorXd& Gamma = solver.compliance();
  EXPECT_TRUE(((Gamma - solver.lower_bound()).array() >= 0).all() && ((solver.upper_bound() - Gamma).array() >= 0).all());

  // the achieved compliance is the statics' one (full floating-base KKT)
  const MatrixXd statics = kkt_task_compliance(J, JS, Gamma);
  const double err = (solver.achieved(0) - statics).norm() / statics.norm();
  std::printf("[measured] HRP-2 achieved vs KKT statics (relative): %.3g\n", err);
  EXPECT_LT(err, 1e-9);

  // joints that do not move the left sole relative to the right one (chest, head, arms:
  // only the two legs' chain does) keep Gamma_ref, the mid-range by default
  MatrixXd Jl(6, na);
  {
    SupportLifting lifting(nv, na, 6);
    ASSERT_EQ(lifting.compute(JS), SupportKind::isostatic);
    lifting.lift(J, Jl);
  }
  int untouched = 0;
  for (int j = 0; j < na; ++j)
    if (Jl.col(j).norm() < 1e-12) {
      ++untouched;
      EXPECT_NEAR(Gamma[j], ref[j], 1e-12) << "joint " << j << " cannot change the foot: it stays at Gamma_ref";
    }
  EXPECT_GE(untouched, 12) << "arms and head do not move the left sole relative to the right one";

  // the bounded optimum beats the clipped unbounded solution (a feasible point)
  ComplianceSettings s;
  s.bounded = false;
  ComplianceSolver free(nv, na, 6, {TaskVech(6, six_d_scaling(0.2), MatrixXd::Ones(6, 6))}, s);
  free.set_reference(ref);
  ASSERT_EQ(free.solve(JS, {&J}, {&gamma_foot}), ComplianceStatus::ok);
  const VectorXd clipped = free.compliance().cwiseMax(solver.lower_bound()).cwiseMin(solver.upper_bound());
  const TaskVech task(6, six_d_scaling(0.2), MatrixXd::Ones(6, 6));
  MatrixXd Cv(21, na);
  VectorXd v(21);
  task.build_rows(Jl, Cv);
  task.build_target(gamma_foot, v);
  const double bounded_cost = (Cv * Gamma - v).norm(), clipped_cost = (Cv * clipped - v).norm();
  std::printf("[measured] HRP-2 foot residual: bounded %.3g, clipped unbounded %.3g, |target| %.3g\n", bounded_cost,
              clipped_cost, v.norm());
  std::printf("[measured] HRP-2 achieved diagonal: %s\n",
              ::testing::PrintToString(solver.achieved(0).diagonal().transpose().eval()).c_str());
  EXPECT_LE(bounded_cost, clipped_cost + 1e-15);
}

// With priorities (sec. 6): the wanted soft directions first (z, roll, pitch of the left
// sole, a 3 x 3 sub-task), then the whole reference; the first level is met exactly when
// the box allows it. Measured: it is not (z 3.3e-4 of 5e-4 wanted, roll and pitch 2.3e-3
// of 2.5e-5: the legs cannot give a soft z without rotating the sole), so what is checked
// is strict priority: level 2 does not change level 1.
TEST(Hrp2, SoftDirectionsFirst) {
  const RightFootStance stance;
  const int nv = stance.nv, na = stance.na;
  const MatrixXd &JS = stance.JS, &J = stance.J, &gamma_foot = stance.gamma_foot;
  const MatrixXd J_soft = J.middleRows(2, 3), gamma_soft = gamma_foot.block(2, 2, 3, 3);
  ComplianceSolver solver(nv, na, 6,
                          {TaskVech(3, Eigen::Vector3d(1, 0.2, 0.2), MatrixXd::Ones(3, 3)),
                           TaskVech(6, six_d_scaling(0.2), MatrixXd::Ones(6, 6))});
  solver.set_stiffness_range(VectorXd::Constant(na, 20.0), VectorXd::Constant(na, 1e6));
  ASSERT_EQ(solver.solve(JS, {&J_soft, &J}, {&gamma_soft, &gamma_foot}), ComplianceStatus::ok);
  const double err = (solver.achieved(0) - gamma_soft).norm() / gamma_soft.norm();
  std::printf("[measured] HRP-2 soft sub-task (z, roll, pitch): unweighted relative error %.3g (the L = 0.2 scaling weighs roll/pitch by L^2)\n", err);
  std::printf("[measured] HRP-2 achieved foot diagonal with priorities: %s\n",
              ::testing::PrintToString(solver.achieved(1).diagonal().transpose().eval()).c_str());
  // level 1 alone gives the same level-1 compliance: level 2 did not degrade it
  ComplianceSolver alone(nv, na, 6, {TaskVech(3, Eigen::Vector3d(1, 0.2, 0.2), MatrixXd::Ones(3, 3))});
  alone.set_stiffness_range(VectorXd::Constant(na, 20.0), VectorXd::Constant(na, 1e6));
  ASSERT_EQ(alone.solve(JS, {&J_soft}, {&gamma_soft}), ComplianceStatus::ok);
  EXPECT_LT((alone.achieved(0) - solver.achieved(0)).norm() / gamma_soft.norm(), 1e-12);
  const MatrixXd statics = kkt_task_compliance(J, JS, solver.compliance());
  EXPECT_LT((solver.achieved(1) - statics).norm() / statics.norm(), 1e-9);
}

}  // namespace
