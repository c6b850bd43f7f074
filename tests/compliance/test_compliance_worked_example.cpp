// The planar 3-link leg standing on its foot (compliance.md sec. 8): the printed numbers
// of the direct model (a), of plain vs bounded least squares (b) and of the hierarchy (c),
// and an independent nonlinear static-equilibrium check of the direct model.
#include "compliance_references.hpp"

#include "compliance/math/compliance_solver.hpp"
#include "compliance/math/support_lifting.hpp"
#include "compliance/math/task_vech.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace {

using namespace compliance_test;
using namespace sotvsa::compliance;

MatrixXd lifted_leg_jacobian() {
  const VectorXd q = PlanarLeg::posture();
  SupportLifting lifting(6, 3, 3);
  EXPECT_EQ(lifting.compute(PlanarLeg::support_jacobian(q)), SupportKind::isostatic);
  MatrixXd Jl(3, 3);
  lifting.lift(PlanarLeg::task_jacobian(q), Jl);
  return Jl;
}

// The printed J_{|S} has 4 decimals: 0.6684 = 0.3 + 0.4 cos 0.4 etc.
TEST(WorkedExample, LiftedJacobianIsThePrintedOne) {
  const MatrixXd Jl = lifted_leg_jacobian();
  MatrixXd printed(3, 3);
  printed << 0.3, 0.6684, 1.0368, 0, 0.1558, 0, -1, -1, -1;
  EXPECT_LT((Jl - printed).cwiseAbs().maxCoeff(), 0.5e-4) << Jl;
  // and exactly its closed form
  MatrixXd exact(3, 3);
  exact << 0.3, 0.3 + 0.4 * std::cos(0.4), 0.3 + 0.8 * std::cos(0.4), 0, 0.4 * std::sin(0.4), 0, -1, -1, -1;
  EXPECT_LT((Jl - exact).cwiseAbs().maxCoeff(), 1e-14);
  // the one-foot shortcut J_a - J_b J_Sb^{-1} J_Sa gives the same matrix
  const VectorXd q = PlanarLeg::posture();
  EXPECT_LT((lift_on_base_block(PlanarLeg::task_jacobian(q), PlanarLeg::support_jacobian(q), 3) - exact).cwiseAbs().maxCoeff(),
            1e-14);
}

// (a) Gamma = (2e-3, 1e-3, 5e-4): the printed gamma (5 significant digits).
TEST(WorkedExample, DirectModelGivesThePrintedCompliance) {
  const MatrixXd Jl = lifted_leg_jacobian();
  const Eigen::Vector3d Gamma(2e-3, 1e-3, 5e-4);
  const MatrixXd gamma = Jl * Gamma.asDiagonal() * Jl.transpose();
  MatrixXd printed(3, 3);
  printed << 1.1643e-3, 1.0412e-4, -1.7868e-3, 1.0412e-4, 2.4263e-5, -1.5577e-4, -1.7868e-3, -1.5577e-4, 3.5000e-3;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(gamma(i, j), printed(i, j), 0.5e-4 * std::abs(printed(i, j)) + 1e-12) << i << "," << j;
  // The paper-like J N S^T is not this (its error is the size of gamma itself): shown with
  // the A = I projector onto ker J_S.
  const VectorXd q = PlanarLeg::posture();
  const MatrixXd JS = PlanarLeg::support_jacobian(q);
  const MatrixXd N = MatrixXd::Identity(6, 6) - JS.transpose() * (JS * JS.transpose()).inverse() * JS;
  const MatrixXd wrong = PlanarLeg::task_jacobian(q) * N * selection(6, 3).transpose();
  EXPECT_GT((wrong * Gamma.asDiagonal() * wrong.transpose() - gamma).norm(), 0.1 * gamma.norm());
}

// (a) independently: Newton-free nonlinear statics on the foot, central differences of
// +-0.01 N (N m). The truncation error is O(h^2 Gamma^3 |J''|) ~ 1e-13 and rounding
// eps |e| / h ~ 3e-15, so 5e-12 absolute (entries up to 3.5e-3) is the honest bound.
TEST(WorkedExample, DirectModelMatchesNonlinearStatics) {
  const MatrixXd Jl = lifted_leg_jacobian();
  for (const Eigen::Vector3d& Gamma : {Eigen::Vector3d(2e-3, 1e-3, 5e-4), Eigen::Vector3d(2e-3, 1e-3, 0.0)}) {
    const MatrixXd linear = Jl * Gamma.asDiagonal() * Jl.transpose();
    const MatrixXd nonlinear = PlanarLeg::nonlinear_compliance(Gamma, 0.01);
    const double err = (linear - nonlinear).cwiseAbs().maxCoeff();
    EXPECT_LT(err, 5e-12) << "Gamma = " << Gamma.transpose() << "\n" << nonlinear;
    std::printf("[measured] nonlinear statics vs J_|S D J_|S' (absolute, Gamma_ankle = %g): %.3g\n", Gamma[2], err);
  }
}

// (a) inverted: (6) recovers Gamma from the gamma it produces (3 joints, 6 equations).
TEST(WorkedExample, SingleLevelRecoversGamma) {
  const MatrixXd Jl = lifted_leg_jacobian();
  const Eigen::Vector3d Gamma(2e-3, 1e-3, 5e-4);
  const MatrixXd gamma = Jl * Gamma.asDiagonal() * Jl.transpose();
  ComplianceSettings s;
  s.bounded = false;
  ComplianceSolver solver(6, 3, 3, {TaskVech(3)}, s);
  solver.set_reference(VectorXd::Zero(3));
  const VectorXd q = PlanarLeg::posture();
  const MatrixXd J = PlanarLeg::task_jacobian(q), JS = PlanarLeg::support_jacobian(q);
  ASSERT_EQ(solver.solve(JS, {&J}, {&gamma}), ComplianceStatus::ok);
  EXPECT_LT((solver.compliance() - Gamma).cwiseAbs().maxCoeff(), 1e-15);
}

struct LegProblem {
  VectorXd q = PlanarLeg::posture();
  MatrixXd J = PlanarLeg::task_jacobian(q), JS = PlanarLeg::support_jacobian(q);
  MatrixXd Jz = J.row(1);
  MatrixXd gamma_star = Eigen::Vector3d(0, 1.0 / 2000, 1.0 / 40000).asDiagonal();
  MatrixXd gamma_zz = MatrixXd::Constant(1, 1, 5e-4);
};

// (b) stiff x, soft z, stiff pitch: plain LS returns negative compliances.
TEST(WorkedExample, PlainLeastSquaresGivesNegativeCompliances) {
  LegProblem p;
  ComplianceSettings s;
  s.bounded = false;
  ComplianceSolver solver(6, 3, 3, {TaskVech(3)}, s);
  solver.set_reference(VectorXd::Zero(3));
  ASSERT_EQ(solver.solve(p.JS, {&p.J}, {&p.gamma_star}), ComplianceStatus::ok);
  const VectorXd& G = solver.compliance();
  EXPECT_NEAR(G[0], -5.58e-5, 0.005e-5);
  EXPECT_NEAR(G[1], 1.449e-4, 0.0005e-4);
  EXPECT_NEAR(G[2], -6.84e-5, 0.005e-5);
  EXPECT_NEAR((solver.achieved(0) - p.gamma_star).norm(), 4.98e-4, 0.005e-4) << "the residual is as big as gamma*";
}

// (b) bounded on [1e-5, 1e-1]: every joint at the stiff bound; with L = 0.2 on the pitch
// row the knee moves to 2.38e-5.
TEST(WorkedExample, BoundedLeastSquaresStaysAtTheStiffBound) {
  LegProblem p;
  ComplianceSolver solver(6, 3, 3, {TaskVech(3)});
  solver.set_bounds(VectorXd::Constant(3, 1e-5), VectorXd::Constant(3, 1e-1));
  solver.set_reference(VectorXd::Constant(3, 1e-3));
  ASSERT_EQ(solver.solve(p.JS, {&p.J}, {&p.gamma_star}), ComplianceStatus::ok);
  EXPECT_LT((solver.compliance() - VectorXd::Constant(3, 1e-5)).cwiseAbs().maxCoeff(), 1e-12) << solver.compliance();

  ComplianceSolver scaled(6, 3, 3, {TaskVech(3, Eigen::Vector3d(1, 1, 0.2), MatrixXd::Ones(3, 3))});
  scaled.set_bounds(VectorXd::Constant(3, 1e-5), VectorXd::Constant(3, 1e-1));
  scaled.set_reference(VectorXd::Constant(3, 1e-3));
  ASSERT_EQ(scaled.solve(p.JS, {&p.J}, {&p.gamma_star}), ComplianceStatus::ok);
  EXPECT_NEAR(scaled.compliance()[0], 1e-5, 1e-12);
  EXPECT_NEAR(scaled.compliance()[1], 2.38e-5, 0.005e-5);
  EXPECT_NEAR(scaled.compliance()[2], 1e-5, 1e-12);
}

// (c) level 1 gamma_zz = 5e-4, level 2 the full gamma*, box [1e-5, 1e-1].
TEST(WorkedExample, BoundedHierarchyGivesTheSoftKnee) {
  LegProblem p;
  ComplianceSolver solver(6, 3, 3, {TaskVech(1), TaskVech(3)});
  solver.set_bounds(VectorXd::Constant(3, 1e-5), VectorXd::Constant(3, 1e-1));
  solver.set_reference(VectorXd::Constant(3, 1e-3));
  ASSERT_EQ(solver.solve(p.JS, {&p.Jz, &p.J}, {&p.gamma_zz, &p.gamma_star}), ComplianceStatus::ok);
  const VectorXd& G = solver.compliance();
  EXPECT_NEAR(G[0], 1e-5, 1e-12);
  EXPECT_NEAR(G[1], 2.0607e-2, 0.00005e-2);
  EXPECT_NEAR(G[2], 1e-5, 1e-12);
  EXPECT_NEAR(solver.achieved(0)(0, 0), 5e-4, 1e-13) << "level 1 is exact";
  EXPECT_NEAR(solver.achieved(1)(0, 0), 9.2e-3, 0.05e-3) << "the price: x compliance";
  EXPECT_NEAR(solver.achieved(1)(2, 2), 2.06e-2, 0.005e-2) << "and pitch compliance";
  // The nonlinear statics agree with the achieved compliance. The knee is 10x softer than
  // in (a), so the O(h^2 Gamma^3) truncation grows ~1e3: h = 1e-3 N keeps it ~1e-12, and
  // rounding eps |e| / h ~ 3e-13; 1e-10 bounds both (doc: 1.2e-10).
  const MatrixXd nonlinear = PlanarLeg::nonlinear_compliance(Eigen::Vector3d(G), 1e-3);
  const double err = (nonlinear - solver.achieved(1)).cwiseAbs().maxCoeff();
  std::printf("[measured] (c) nonlinear statics vs achieved (absolute): %.3g\n", err);
  EXPECT_LT(err, 1e-10);
}

TEST(WorkedExample, UnboundedHierarchyGivesNegativeHipAndAnkle) {
  LegProblem p;
  ComplianceSettings s;
  s.bounded = false;
  ComplianceSolver solver(6, 3, 3, {TaskVech(1), TaskVech(3)}, s);
  solver.set_reference(VectorXd::Zero(3));
  ASSERT_EQ(solver.solve(p.JS, {&p.Jz, &p.J}, {&p.gamma_zz, &p.gamma_star}), ComplianceStatus::ok);
  const VectorXd& G = solver.compliance();
  EXPECT_NEAR(G[0], -0.0122, 0.00005);
  EXPECT_NEAR(G[1], 0.0206, 0.00005);
  EXPECT_NEAR(G[2], -0.0089, 0.00005);
}

}  // namespace
