// The per-tick solve allocates nothing once its sizes have settled: measured with the
// allocation counter of tests/support around solves on new data of the same structure
// (na = 30, one foot; bounded, unbounded and double support).
#include "compliance_references.hpp"

#include "compliance/math/compliance_solver.hpp"

#include "allocation_counter.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace {

using namespace compliance_test;
using namespace sotvsa::compliance;

struct Humanoid {
  static constexpr int na = 30, nv = 36;
  int ns;
  std::vector<MatrixXd> J, targets;
  MatrixXd JS;
  Humanoid(int ns_, std::mt19937& rng) : ns(ns_) {
    JS = random_matrix(ns, nv, rng);
    for (int m : {6, 6, 3}) {
      J.push_back(random_matrix(m, nv, rng));
      targets.push_back(random_psd(m, rng, 0.05));
    }
  }
  // New data, same structure (as from one tick to the next).
  void perturb(std::mt19937& rng) {
    JS += random_matrix(ns, nv, rng, 1e-2);
    for (auto& j : J) j += random_matrix(j.rows(), nv, rng, 1e-2);
  }
  std::vector<const MatrixXd*> Js() const { return {&J[0], &J[1], &J[2]}; }
  std::vector<const MatrixXd*> gammas() const { return {&targets[0], &targets[1], &targets[2]}; }
};

long allocations_of_a_steady_solve(int ns, bool bounded, ComplianceSettings s = {}) {
  std::mt19937 rng(41);
  Humanoid robot(ns, rng);
  s.bounded = bounded;
  ComplianceSolver solver(Humanoid::nv, Humanoid::na, ns, {TaskVech(6, six_d_scaling(0.2), MatrixXd::Ones(6, 6)), TaskVech(6), TaskVech(3)}, s);
  solver.set_bounds(VectorXd::Constant(Humanoid::na, 1e-4), VectorXd::Constant(Humanoid::na, 1e-1));
  const auto J = robot.Js(), g = robot.gammas();
  solver.solve(robot.JS, J, g);  // the first solve settles the ranks' sizes
  long worst = 0;
  for (int tick = 0; tick < 5; ++tick) {
    robot.perturb(rng);
    ComplianceStatus status{};
    const long heap = sotvsa::test::allocations_during([&] { status = solver.solve(robot.JS, J, g); });
    worst = std::max(worst, heap);
    EXPECT_TRUE(status == ComplianceStatus::ok || status == ComplianceStatus::not_optimal) << describe(status);
  }
  return worst;
}

TEST(Allocation, BoundedSolveOnOneFootAllocatesNothing) { EXPECT_EQ(allocations_of_a_steady_solve(6, true), 0); }
TEST(Allocation, UnboundedSolveOnOneFootAllocatesNothing) { EXPECT_EQ(allocations_of_a_steady_solve(6, false), 0); }
// weak joints dropped from the levels (a threshold large enough that random columns fall below it)
TEST(Allocation, BoundedSolveDroppingWeakJointsAllocatesNothing) {
  ComplianceSettings s;
  s.weak_joint_threshold = 0.5;
  EXPECT_EQ(allocations_of_a_steady_solve(6, true, s), 0);
}
TEST(Allocation, DoubleSupportSolveAllocatesNothing) { EXPECT_EQ(allocations_of_a_steady_solve(12, true), 0); }
// the same cold each time (no warm start: one-foot start, two Newton runs), and with LM
TEST(Allocation, ColdDoubleSupportSolveAllocatesNothing) {
  ComplianceSettings s;
  s.warm_start = false;
  EXPECT_EQ(allocations_of_a_steady_solve(12, true, s), 0);
}
// the cold solve as before (LM to its cap from both starts, Newton from the better)
TEST(Allocation, ColdDoubleSupportSolveAsBeforeAllocatesNothing) {
  ComplianceSettings s;
  s.warm_start = false;
  s.cold = ColdStart::lm_then_newton;
  EXPECT_EQ(allocations_of_a_steady_solve(12, true, s), 0);
}
TEST(Allocation, DoubleSupportSolveByLevenbergMarquardtAllocatesNothing) {
  ComplianceSettings s;
  s.hyperstatic = HyperstaticMethod::levenberg_marquardt;
  EXPECT_EQ(allocations_of_a_steady_solve(12, true, s), 0);
}

// A contact made or broken between two solves (the support's rank changes: two feet,
// hyperstatic, then one foot's rows zeroed, isostatic, and back) allocates nothing, not
// even the first time: the support's null-space storage is sized for every rank.
TEST(Allocation, AContactMadeAndBrokenBetweenSolvesAllocatesNothing) {
  std::mt19937 rng(43);
  Humanoid robot(12, rng);
  ComplianceSolver solver(Humanoid::nv, Humanoid::na, 12, {TaskVech(6, six_d_scaling(0.2), MatrixXd::Ones(6, 6)), TaskVech(6), TaskVech(3)});
  solver.set_bounds(VectorXd::Constant(Humanoid::na, 1e-4), VectorXd::Constant(Humanoid::na, 1e-1));
  const auto J = robot.Js(), g = robot.gammas();
  MatrixXd one_foot = robot.JS;
  one_foot.bottomRows(6).setZero();  // the second foot lifted: its rows are zero
  ASSERT_EQ(solver.solve(robot.JS, J, g), ComplianceStatus::ok);  // sizes settle on two feet
  for (int k = 0; k < 3; ++k) {
    ComplianceStatus lifted{}, landed{};
    EXPECT_EQ(sotvsa::test::allocations_during([&] { lifted = solver.solve(one_foot, J, g); }), 0) << "switch " << k;
    EXPECT_TRUE(lifted == ComplianceStatus::ok || lifted == ComplianceStatus::not_optimal) << describe(lifted);
    EXPECT_EQ(solver.support_kind(), SupportKind::isostatic);
    EXPECT_EQ(sotvsa::test::allocations_during([&] { landed = solver.solve(robot.JS, J, g); }), 0) << "switch " << k;
    EXPECT_TRUE(landed == ComplianceStatus::ok || landed == ComplianceStatus::not_optimal) << describe(landed);
    EXPECT_EQ(solver.support_kind(), SupportKind::hyperstatic);
  }
}

// A task that loses rank between two solves (a singular posture: here the first task's
// Jacobian loses three rows, so every lower level sees more freedom) and regains it
// allocates nothing either: each level keeps an SVD for every freedom it can see.
TEST(Allocation, ATaskLosingAndRegainingRankBetweenSolvesAllocatesNothing) {
  for (bool bounded : {false, true}) {
    std::mt19937 rng(44);
    Humanoid robot(6, rng);
    ComplianceSettings s;
    s.bounded = bounded;
    ComplianceSolver solver(Humanoid::nv, Humanoid::na, 6, {TaskVech(6, six_d_scaling(0.2), MatrixXd::Ones(6, 6)), TaskVech(6), TaskVech(3)}, s);
    solver.set_bounds(VectorXd::Constant(Humanoid::na, 1e-4), VectorXd::Constant(Humanoid::na, 1e-1));
    const auto g = robot.gammas();
    const MatrixXd full = robot.J[0];
    MatrixXd singular = full;
    singular.bottomRows(3).setZero();
    const std::vector<const MatrixXd*> J_full = {&full, &robot.J[1], &robot.J[2]};
    const std::vector<const MatrixXd*> J_singular = {&singular, &robot.J[1], &robot.J[2]};
    ASSERT_TRUE(solver.solve(robot.JS, J_full, g) == ComplianceStatus::ok ||
                solver.status() == ComplianceStatus::not_optimal);  // sizes settle at full rank
    for (int k = 0; k < 3; ++k) {
      for (const auto* J : {&J_singular, &J_full}) {
        ComplianceStatus status{};
        EXPECT_EQ(sotvsa::test::allocations_during([&] { status = solver.solve(robot.JS, *J, g); }), 0)
            << (bounded ? "bounded" : "unbounded") << ", switch " << k << (J == &J_singular ? ", singular" : ", full");
        EXPECT_TRUE(status == ComplianceStatus::ok || status == ComplianceStatus::not_optimal) << describe(status);
      }
    }
  }
}

}  // namespace

namespace {
// The counter does see this library's allocations (so the zeros above mean something).
TEST(Allocation, TheCounterSeesASetup) {
  sotvsa::test::AllocationCounter counter;
  sotvsa::compliance::ComplianceSolver solver(12, 6, 6, {sotvsa::compliance::TaskVech(3)});
  EXPECT_GT(counter.count(), 0);
}
}  // namespace
