// The per-tick solve allocates nothing once the sizes are set: on the HRP-2-sized model
// (nv = 36, na = 30, two 6-D feet) with each metric and damped levels, on a random system
// with redundant corner-point supports, and across a change of rank from one tick to the
// next (the null-space bases change size: this is why the SVD works on preallocated blocks).
// tests/support's AllocationCounter counts this thread's heap allocations, Eigen's
// (through malloc) included: the eigen-decompositions go through SymmetricEigen because
// Eigen's SelfAdjointEigenSolver allocates on every call.
#include "hrp2_standing.hpp"
#include "random_systems.hpp"

#include "allocation_counter.hpp"

#include <gtest/gtest.h>


namespace sotvsa::sot::test {
namespace {

TEST(SotAllocation, CountingWorks) {
  sotvsa::test::AllocationCounter counter;
  auto* p = new Eigen::VectorXd(10);
  const long n = counter.count();
  delete p;
  EXPECT_GE(n, 1);
}

TEST(SotAllocation, TheWholeBodySolveAllocatesNothingForEveryMetric) {
  Hrp2Standing robot;
  std::mt19937 rng(1);
  robot.v = random_vector(robot.nv, rng, 0.2);
  robot.update();
  for (Metric metric : {Metric::moore_penrose, Metric::support_consistent, Metric::weighted}) {
    HierarchySettings hs;
    hs.metric = metric;
    WholeBodyInverseDynamics id(robot.nv, robot.na, 12, {3, 3, robot.na}, hs);
    id.set_damping(2, 0.1);
    const Eigen::Matrix3d R_ref = exp_so3(Eigen::Vector3d(0, 0.1, 0)) * robot.R_chest;
    robot.fill_tasks(id, Eigen::Vector3d(0.1, 0, 0.3), R_ref);
    long allocations = 0;
    {
      sotvsa::test::AllocationCounter counter;
      for (int k = 0; k < 5; ++k) {
        EXPECT_TRUE(id.solve(robot.M, robot.b, robot.Js, robot.as));
        // the task references of the next tick, as a controller computes them
        robot.fill_tasks(id, Eigen::Vector3d(0.1, 0, 0.3 + 0.01 * k), R_ref);
      }
      allocations = counter.count();
    }
    EXPECT_EQ(allocations, 0) << "metric " << static_cast<int>(metric);
  }
}

TEST(SotAllocation, ARankChangeBetweenTicksAllocatesNothing) {
  std::mt19937 rng(2);
  const System s = random_system(Support::corner_points, rng);
  for (Metric metric : {Metric::moore_penrose, Metric::support_consistent}) {
    HierarchySettings hs;
    hs.metric = metric;
    WholeBodyInverseDynamics id(s.nv, s.na, 12, {4, 3, 8}, hs);
    const MatrixXd J0 = random_matrix(4, s.nv, rng), J1 = random_matrix(3, s.nv, rng), J2 = random_matrix(8, s.nv, rng);
    id.task(0).J = J0;
    id.task(1).J = J1;
    id.task(2).J = J2;
    id.task(2).ddx_ref.setOnes();
    ASSERT_TRUE(id.solve(s.A, s.b, s.Js, s.as));
    const int free_full_rank = id.hierarchy().free_dimension();
    long allocations = 0;
    int free_deficient = 0;
    {
      sotvsa::test::AllocationCounter counter;
      id.task(0).J.row(3) = id.task(0).J.row(2);  // level 1 loses a rank: more freedom below
      id.task(1).J.row(0).setZero();
      EXPECT_TRUE(id.solve(s.A, s.b, s.Js, s.as));
      free_deficient = id.hierarchy().free_dimension();
      id.task(0).J = J0;  // and back
      id.task(1).J = J1;
      EXPECT_TRUE(id.solve(s.A, s.b, s.Js, s.as));
      allocations = counter.count();
    }
    EXPECT_EQ(allocations, 0) << "metric " << static_cast<int>(metric);
    EXPECT_EQ(id.hierarchy().level(0).rank, 4);
    EXPECT_EQ(free_deficient, free_full_rank);  // the lost ranks were taken by level 3
    EXPECT_LT(id.hierarchy().level(2).rank, 8);
  }
}

TEST(SotAllocation, TaskReferencesAllocateNothing) {
  Eigen::VectorXd a = Eigen::VectorXd::Ones(6), e = Eigen::VectorXd::Ones(6), out(6);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity(), T_ref = Eigen::Matrix4d::Identity();
  T_ref.topLeftCorner<3, 3>() = exp_so3(Eigen::Vector3d(0.3, 0.2, 0.1));
  sotvsa::test::AllocationCounter counter;
  const auto err = frame_error(T_ref, T);
  e = err;
  pd_acceleration(a, e, a, a, 10.0, 2.0, out);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_TRUE(out.allFinite());
}

}  // namespace
}  // namespace sotvsa::sot::test
