// Misses are reported (issue 16 item 3): per task axis, the achieved compliance against
// the reference, the error, and for an axis out of reach which joints at their bounds
// limit it. Checked against closed forms on a fixed base (gamma = J K^-1 J^T, every joint
// at a known bound), KKT statics on HRP-2 and on two feet, and central differences of the
// statics for each joint's share of an axis.
#include "compliance_references.hpp"

#include "compliance/math/compliance_solver.hpp"

#include "dynamics/math/data.hpp"
#include "dynamics/math/jacobian.hpp"
#include "dynamics/math/model.hpp"
#include "dynamics/math/urdf.hpp"

#include "allocation_counter.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

namespace {

using namespace compliance_test;
using namespace sotvsa::compliance;
namespace dyn = sotvsa::dynamics;

// A fixed base (ns = 0, nv = na), one 1-D task: gamma = sum_j J_j^2 / K_j. Joint 2 does
// not move the task.
struct FixedBaseAxis {
  static constexpr int na = 5;
  MatrixXd J{1, na};
  VectorXd K_min = VectorXd::Constant(na, 10.0), K_max = VectorXd::Constant(na, 100.0);
  FixedBaseAxis() { J << 1.0, 0.5, 0.0, 2.0, -1.0; }
  ComplianceSolver solver() const {
    ComplianceSolver s(na, na, 0, {TaskVech(1)});
    s.set_stiffness_range(K_min, K_max);
    return s;
  }
  // The closed form J K^-1 J^T with every joint that moves the task at stiffness K.
  double closed_form(const VectorXd& K) const { return (J * K.cwiseInverse().asDiagonal() * J.transpose())(0, 0); }
};

TEST(ComplianceMisses, TooSoftOutOfReachNamesTheJointsAtKmax) {
  const FixedBaseAxis axis;
  ComplianceSolver solver = axis.solver();
  const MatrixXd asked = MatrixXd::Constant(1, 1, 0.01);  // below sum J_j^2 / K_max = 0.0625
  ASSERT_EQ(solver.solve(MatrixXd(0, axis.na), {&axis.J}, {&asked}), ComplianceStatus::ok);
  const double stiffest = axis.closed_form(axis.K_max);
  const VectorXd K = solver.compliance().cwiseInverse();
  const ComplianceMisses& m = solver.misses();
  // the achieved compliance, the closed form of the returned stiffnesses, and the one of
  // every moving joint at K_max (what the solver must have chosen)
  EXPECT_NEAR(m.achieved(0)[0], axis.closed_form(K), 1e-15);
  EXPECT_NEAR(m.achieved(0)[0], stiffest, 1e-15);
  EXPECT_NEAR(m.error(0)[0], stiffest - 0.01, 1e-15);
  EXPECT_NEAR(m.relative_error(0)[0], (stiffest - 0.01) / 0.01, 1e-12);
  EXPECT_NEAR(m.reach_min(0)[0], stiffest, 1e-15);
  EXPECT_NEAR(m.reach_max(0)[0], axis.closed_form(axis.K_min), 1e-15);
  EXPECT_EQ(m.misses(), 1);
  EXPECT_EQ(m.verdict(0, 0), AxisVerdict::too_soft);
  EXPECT_EQ(m.cause(0, 0), MissCause::out_of_reach);
  for (int j = 0; j < axis.na; ++j)
    EXPECT_EQ(m.limits(0, 0, j), axis.J(0, j) != 0) << "joint " << j << ": at K_max and moving the axis";
  const std::string text = m.describe({"foot"});
  std::printf("[measured] diagnosis: %s\n", text.c_str());
  EXPECT_NE(text.find("foot.0: achieved 0.0625, asked 0.01"), std::string::npos) << text;
  EXPECT_NE(text.find("out of reach"), std::string::npos) << text;
  EXPECT_NE(text.find("joint 3 (64 %)"), std::string::npos) << text;  // 4/6.25 of the axis's compliance
  EXPECT_EQ(text.find("joint 2"), std::string::npos) << text;
}

TEST(ComplianceMisses, TooStiffOutOfReachNamesTheJointsAtKmin) {
  const FixedBaseAxis axis;
  ComplianceSolver solver = axis.solver();
  const MatrixXd asked = MatrixXd::Constant(1, 1, 1.0);  // above sum J_j^2 / K_min = 0.625
  ASSERT_EQ(solver.solve(MatrixXd(0, axis.na), {&axis.J}, {&asked}), ComplianceStatus::ok);
  const ComplianceMisses& m = solver.misses();
  const double softest = axis.closed_form(axis.K_min);
  EXPECT_NEAR(m.achieved(0)[0], softest, 1e-15);
  EXPECT_NEAR(m.error(0)[0], softest - 1.0, 1e-15);
  EXPECT_EQ(m.verdict(0, 0), AxisVerdict::too_stiff);
  EXPECT_EQ(m.cause(0, 0), MissCause::out_of_reach);
  for (int j = 0; j < axis.na; ++j) {
    EXPECT_EQ(m.limits(0, 0, j), axis.J(0, j) != 0) << "joint " << j;
    EXPECT_EQ(m.at_soft_bound(j), axis.J(0, j) != 0) << "joint " << j;
  }
  EXPECT_NE(m.describe({"foot"}).find("at their soft bound (K_min, or |tau|/delta_max), moving it: joint 3"), std::string::npos) << m.describe({"foot"});
}

TEST(ComplianceMisses, AReachableReferenceIsMet) {
  const FixedBaseAxis axis;
  ComplianceSolver solver = axis.solver();
  const MatrixXd asked = MatrixXd::Constant(1, 1, 0.3);
  ASSERT_EQ(solver.solve(MatrixXd(0, axis.na), {&axis.J}, {&asked}), ComplianceStatus::ok);
  const ComplianceMisses& m = solver.misses();
  const double achieved = axis.closed_form(solver.compliance().cwiseInverse());
  report("reachable axis: |closed form - reference| (relative)", std::abs(achieved - 0.3) / 0.3);
  EXPECT_NEAR(achieved, 0.3, 1e-12);
  EXPECT_NEAR(m.error(0)[0], achieved - 0.3, 1e-15);
  EXPECT_EQ(m.misses(), 0);
  EXPECT_EQ(m.verdict(0, 0), AxisVerdict::met);
  EXPECT_EQ(m.describe({"foot"}), "");
}

// Two axes moved by the same joints in the same way always get the same compliance: asked
// 0.1 and 0.5 (each in reach alone), the fit gives both 0.3, a compromise, no joint at a bound.
TEST(ComplianceMisses, ConflictingAxesAreACompromise) {
  constexpr int na = 2;
  MatrixXd J(2, na);
  J << 1, 1, 1, 1;
  ComplianceSolver solver(na, na, 0, {TaskVech(2, VectorXd::Ones(2), MatrixXd::Identity(2, 2))});
  solver.set_stiffness_range(VectorXd::Constant(na, 1.0), VectorXd::Constant(na, 100.0));
  MatrixXd asked = MatrixXd::Zero(2, 2);
  asked.diagonal() << 0.1, 0.5;
  ASSERT_EQ(solver.solve(MatrixXd(0, na), {&J}, {&asked}), ComplianceStatus::ok);
  const ComplianceMisses& m = solver.misses();
  EXPECT_NEAR(m.achieved(0)[0], 0.3, 1e-12);
  EXPECT_NEAR(m.achieved(0)[1], 0.3, 1e-12);
  EXPECT_EQ(m.verdict(0, 0), AxisVerdict::too_soft);
  EXPECT_EQ(m.verdict(0, 1), AxisVerdict::too_stiff);
  EXPECT_EQ(m.cause(0, 0), MissCause::compromise);
  EXPECT_EQ(m.cause(0, 1), MissCause::compromise);
  for (int j = 0; j < na; ++j) EXPECT_FALSE(m.limits(0, 0, j) || m.limits(0, 1, j));
  const std::string text = m.describe({"t"});
  EXPECT_NE(text.find("a compromise with the other axes or tasks"), std::string::npos) << text;
  EXPECT_NE(text.find("no joint that carries it is at K_max"), std::string::npos) << text;
}

// A weight of 0 on an axis ("don't care") is never a miss.
TEST(ComplianceMisses, DontCareAxesAreNotMisses) {
  constexpr int na = 2;
  MatrixXd J(2, na);
  J << 1, 1, 1, 1;
  MatrixXd W = MatrixXd::Zero(2, 2);
  W(0, 0) = 1;
  ComplianceSolver solver(na, na, 0, {TaskVech(2, VectorXd::Ones(2), W)});
  solver.set_stiffness_range(VectorXd::Constant(na, 1.0), VectorXd::Constant(na, 100.0));
  MatrixXd asked = MatrixXd::Zero(2, 2);
  asked.diagonal() << 0.1, 0.5;
  ASSERT_EQ(solver.solve(MatrixXd(0, na), {&J}, {&asked}), ComplianceStatus::ok);
  EXPECT_EQ(solver.misses().verdict(0, 0), AxisVerdict::met);
  EXPECT_EQ(solver.misses().verdict(0, 1), AxisVerdict::dont_care);
  EXPECT_NEAR(solver.misses().error(0)[1], 0.1 - 0.5, 1e-12);  // reported all the same
  EXPECT_EQ(solver.misses().misses(), 0);
}

// HRP-2 on its right foot, the paper's reference for the left sole: the error per axis
// against the KKT statics of the returned Gamma, the rotations' reach against the statics
// at K_max, and each limiting joint's share against central differences of the statics.
TEST(ComplianceMisses, Hrp2FootRotationsOutOfReach) {
  const std::string urdf = std::string(SOTVSA_SOURCE_DIR) + "/scripts/models/hrp2_vsa.urdf";
  const dyn::Model model = dyn::load_urdf(urdf);
  dyn::Data data(model);
  dyn::compute_joint_jacobians(model, data, dyn::load_urdf_posture(urdf, model, "half_sitting"));
  const int nv = model.nv, na = nv - 6;
  MatrixXd JS = MatrixXd::Zero(6, nv), J = MatrixXd::Zero(6, nv);
  dyn::frame_jacobian(model, data, model.frame_id("r_sole"), dyn::ReferenceFrame::local_world_aligned, JS);
  dyn::frame_jacobian(model, data, model.frame_id("l_sole"), dyn::ReferenceFrame::local_world_aligned, J);
  VectorXd d(6);
  d << 0, 0, 1.0 / 2000, 1.0 / 40000, 1.0 / 40000, 0;
  const MatrixXd gamma_foot = d.asDiagonal();
  ComplianceSolver solver(nv, na, 6, {TaskVech(6, six_d_scaling(0.2), MatrixXd::Ones(6, 6))});
  solver.set_stiffness_range(VectorXd::Constant(na, 20.0), VectorXd::Constant(na, 2e4));
  ASSERT_EQ(solver.solve(JS, {&J}, {&gamma_foot}), ComplianceStatus::ok);
  const VectorXd& Gamma = solver.compliance();
  const ComplianceMisses& m = solver.misses();
  const MatrixXd statics = kkt_task_compliance(J, JS, Gamma);
  const MatrixXd stiffest = kkt_task_compliance(J, JS, solver.lower_bound());
  double worst_error = 0, worst_reach = 0;
  for (int a = 0; a < 6; ++a) {
    worst_error = std::max(worst_error, std::abs(m.error(0)[a] - (statics(a, a) - d[a])) / statics(a, a));
    worst_reach = std::max(worst_reach, std::abs(m.reach_min(0)[a] - stiffest(a, a)) / stiffest(a, a));
  }
  for (int a : {3, 4}) {  // rx, ry: 2.5e-5 asked, the legs at K_max give more
    EXPECT_EQ(m.verdict(0, a), AxisVerdict::too_soft) << "axis " << a;
    EXPECT_EQ(m.cause(0, a), MissCause::out_of_reach) << "axis " << a;
    EXPECT_GT(stiffest(a, a), 1.1 * d[a]) << "axis " << a;
    int limiting = 0;
    for (int j = 0; j < na; ++j) {
      // share_j = Gamma_j d gamma_aa / d Gamma_j, by central differences of the statics
      const double h = 1e-6 * Gamma[j];
      VectorXd up = Gamma, down = Gamma;
      up[j] += h;
      down[j] -= h;
      const double share =
          Gamma[j] * (kkt_task_compliance(J, JS, up)(a, a) - kkt_task_compliance(J, JS, down)(a, a)) / (2 * h) / statics(a, a);
      if (m.limits(0, a, j)) {
        ++limiting;
        EXPECT_NEAR(Gamma[j], solver.lower_bound()[j], 1e-12 * Gamma[j]) << "joint " << j << " limits: at K_max";
        EXPECT_GE(share, 0.9 * m.settings().share_floor) << "joint " << j;
      } else if (m.at_stiff_bound(j)) {
        EXPECT_LE(share, 1.1 * m.settings().share_floor) << "joint " << j << " at K_max but not listed";
      }
    }
    EXPECT_GE(limiting, 2) << "axis " << a << ": the leg's joints at K_max";
  }
  std::printf("[measured] HRP-2 diagnosis:\n%s\n", m.describe({"l_sole"}).c_str());
  EXPECT_TRUE(worst_below("HRP-2 axis error vs KKT statics (relative)", worst_error, 1e-9));
  EXPECT_TRUE(worst_below("HRP-2 reach (every joint at K_max) vs KKT statics (relative)", worst_reach, 1e-9));
}

// Two feet (hyperstatic): the error per axis against the KKT statics on both feet.
TEST(ComplianceMisses, TwoFeetErrorEqualsKktStatics) {
  std::mt19937 rng(161);
  constexpr int na = 12, nv = 18;
  double worst = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const MatrixXd JS = random_matrix(12, nv, rng), J = random_matrix(6, nv, rng);
    const MatrixXd asked = random_psd(6, rng, 0.05);
    ComplianceSolver solver(nv, na, 12, {TaskVech(6)});
    solver.set_stiffness_range(VectorXd::Constant(na, 1.0), VectorXd::Constant(na, 1e3));
    const ComplianceStatus s = solver.solve(JS, {&J}, {&asked});
    ASSERT_TRUE(s == ComplianceStatus::ok || s == ComplianceStatus::not_optimal) << describe(s);
    ASSERT_EQ(solver.support_kind(), SupportKind::hyperstatic);
    const MatrixXd statics = kkt_task_compliance(J, JS, solver.compliance());
    for (int a = 0; a < 6; ++a) {
      const double e = statics(a, a) - asked(a, a);
      worst = std::max(worst, std::abs(solver.misses().error(0)[a] - e) / statics.norm());
      EXPECT_NEAR(solver.misses().achieved(0)[a], statics(a, a), 1e-9 * statics.norm());
    }
  }
  EXPECT_TRUE(worst_below("two feet: axis error vs KKT statics (relative to |gamma|)", worst, 1e-9));
}

TEST(ComplianceMisses, AMissedSolveAllocatesNothing) {
  std::mt19937 rng(162);
  constexpr int na = 30, nv = 36;
  for (int ns : {6, 12}) {
    MatrixXd JS = random_matrix(ns, nv, rng), J = random_matrix(6, nv, rng);
    MatrixXd asked = MatrixXd::Zero(6, 6);
    asked.diagonal().setConstant(1e-9);  // far stiffer than K_max allows: every axis missed
    ComplianceSolver solver(nv, na, ns, {TaskVech(6)});
    solver.set_stiffness_range(VectorXd::Constant(na, 10.0), VectorXd::Constant(na, 1e3));
    const std::vector<const MatrixXd*> Js{&J}, gammas{&asked};
    ASSERT_NE(solver.solve(JS, Js, gammas), ComplianceStatus::solver_failed);
    ASSERT_GT(solver.misses().misses(), 0);
    JS += random_matrix(ns, nv, rng, 1e-2);
    J += random_matrix(6, nv, rng, 1e-2);
    EXPECT_EQ(sotvsa::test::allocations_during([&] { solver.solve(JS, Js, gammas); }), 0) << "ns = " << ns;
    EXPECT_GT(solver.misses().misses(), 0);
  }
}

}  // namespace
