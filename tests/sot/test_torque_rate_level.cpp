// The torque-rate level of ConstrainedInverseDynamics (docs/hqp.md sec. 6.14) on a
// 2-joint fixed base whose exact lexicographic optimum jumps at a known solve, against
// closed forms that do not come from the solver:
//   tau = M qdd + b, M = diag(2, 3), b = (1, -1); task 0 (a bound) qdd_0 <= u, task 1 qdd = r.
//   Exact optimum: qdd = (min(r_0, u), r_1), so tau_0 = 2 min(r_0, u) + 1, tau_1 = 3 r_1 - 1.
// With u switched from +inf to 1 at solve k0 (r = (4, 1)), tau_0 jumps 9 -> 3: rate-bounded,
// it goes 9 - s, 9 - 2 s, ... (each step exactly s, the task below giving way; tau_1, which
// the exact optimum does not move, held) and is the exact optimum again once within one step. A hard torque limit switched on instead is met
// at once (the rate level yields: its violation is the closed-form excess). A reference that
// steps with the same active set is the exact optimum under on_change and rate-limited under
// always. KKT of every level at every solve (hqp_reference.hpp), and no allocation.
#include "sot/math/constrained_inverse_dynamics.hpp"

#include "hqp_reference.hpp"

#include "allocation_counter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace sotvsa::sot::test {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct TwoJoints {
  MatrixXd M = Eigen::Vector2d(2.0, 3.0).asDiagonal();
  VectorXd b = Eigen::Vector2d(1.0, -1.0);
  ConstrainedInverseDynamics id{2, 2, 0, {1, 2}};
  explicit TwoJoints(double step) {
    id.task(0).J = Eigen::RowVector2d(1.0, 0.0);
    id.task(0).lower = VectorXd::Constant(1, -kInf);
    id.task(0).upper = VectorXd::Constant(1, kInf);
    id.task(1).J = MatrixXd::Identity(2, 2);
    id.task(1).set_reference(Eigen::Vector2d(4.0, 1.0));
    id.torque_step().setConstant(step);
  }
  void set_u(double u) { id.task(0).upper(0) = u; }
  void set_r0(double r0) { id.task(1).lower(0) = id.task(1).upper(0) = r0; }
  bool solve() { return id.solve(M, b); }
};

// The exact optimum's torque (closed form).
Eigen::Vector2d exact_tau(double r0, double u, double tau_max = kInf) {
  return {std::min(2.0 * std::min(r0, u) + 1.0, tau_max), 3.0 * 1.0 - 1.0};
}

void expect_kkt_every_level(const ConstrainedInverseDynamics& id, const char* what, int k) {
  for (int l = 0; l < id.problem().levels(); ++l)
    EXPECT_TRUE(kkt_holds(id.problem(), id.workspace().x, l, 1e-9)) << what << ", solve " << k << ": level " << l;
}

TEST(TorqueRateLevel, AnActivatedBoundIsFollowedAtTheRateThenTheExactOptimum) {
  const double s = 1.5;
  const int k0 = 5;
  TwoJoints rated(s), exact(kInf);
  double previous = 0.0;
  int engaged = 0;
  for (int k = 0; k < 14; ++k) {
    const double u = k < k0 ? kInf : 1.0;
    rated.set_u(u);
    exact.set_u(u);
    ASSERT_TRUE(rated.solve());
    ASSERT_TRUE(exact.solve());
    ASSERT_EQ(rated.id.status(), HqpStatus::optimal);
    const Eigen::Vector2d reference = exact_tau(4.0, u);
    EXPECT_LT((exact.id.tau() - reference).norm(), 1e-12) << "the exact optimum, solve " << k;
    // closed form of the rate-bounded torque: from 9 down by s a solve to 3
    const double expected0 = k < k0 ? 9.0 : std::max(3.0, 9.0 - s * (k - k0 + 1));
    EXPECT_NEAR(rated.id.tau()(0), expected0, 1e-12) << "solve " << k;
    EXPECT_NEAR(rated.id.tau()(1), reference(1), 1e-12) << "solve " << k;  // the other joint: exact
    if (k > 0) {
      EXPECT_LE(std::abs(rated.id.tau()(0) - previous), s + 1e-12) << "solve " << k;
    }
    // away from the transition the same as the exact optimum; within it, the task below
    // (qdd_0 <= 1) gives way by (tau_0 - 3) / 2, the rate level not at all
    if (rated.id.rate_engaged()) {
      ++engaged;
      EXPECT_EQ(rated.id.torque_rate_binding(0), -1) << "solve " << k;
      // the other joint, which the exact optimum does not move, is held where it is
      EXPECT_EQ(rated.id.torque_rate_binding(1), -1) << "solve " << k;
      EXPECT_NEAR(rated.id.residual_norm(0), (rated.id.tau()(0) - 3.0) / 2.0, 1e-12) << "solve " << k;
      EXPECT_LT((rated.id.exact_tau() - reference).norm(), 1e-12) << "solve " << k;
      EXPECT_EQ(rated.id.torque_rate_violation(), 0.0);
    } else {
      EXPECT_LT((rated.id.tau() - exact.id.tau()).norm(), 1e-12) << "solve " << k;
    }
    EXPECT_EQ(rated.id.active_set_changed(), k == k0) << "solve " << k;
    expect_kkt_every_level(rated.id, "rate-bounded", k);
    previous = rated.id.tau()(0);
  }
  EXPECT_EQ(engaged, 3);  // 7.5, 6, 4.5; then 3 is one step away: the exact optimum
}

TEST(TorqueRateLevel, AHardBoundIsMetAtOnceAndTheRateLevelYieldsTheLeast) {
  const double s = 1.5;
  TwoJoints rated(s);
  ASSERT_TRUE(rated.solve());
  EXPECT_NEAR(rated.id.tau()(0), 9.0, 1e-12);
  // the torque limit switched on at 3.5: the hard level above the rate level holds exactly
  rated.id.torque_upper()(0) = 3.5;
  ASSERT_TRUE(rated.solve());
  EXPECT_EQ(rated.id.status(), HqpStatus::optimal);
  EXPECT_NEAR(rated.id.tau()(0), 3.5, 1e-12);
  EXPECT_EQ(rated.id.torque_at_limit(0), 1);
  // the least violation of the rate level: the step of 5.5 beyond s
  EXPECT_NEAR(rated.id.torque_rate_violation(), 5.5 - s, 1e-12);
  EXPECT_NEAR(rated.id.tau()(1), exact_tau(4.0, kInf)(1), 1e-12);
  expect_kkt_every_level(rated.id, "hard bound", 1);
}

TEST(TorqueRateLevel, AFastReferenceIsExactOnChangeAndRateLimitedAlways) {
  const double s = 1.5;
  TwoJoints on_change(s), always(s);
  always.id.rate_trigger() = RateTrigger::always;
  for (int k = 0; k < 8; ++k) {
    const double r0 = k < 3 ? 4.0 : 8.0;  // tau_0: 9 -> 17, no bound involved
    on_change.set_r0(r0);
    always.set_r0(r0);
    ASSERT_TRUE(on_change.solve());
    ASSERT_TRUE(always.solve());
    EXPECT_FALSE(on_change.id.active_set_changed()) << "solve " << k;
    EXPECT_NEAR(on_change.id.tau()(0), exact_tau(r0, kInf)(0), 1e-12) << "solve " << k;
    const double ramped = k < 3 ? 9.0 : std::min(17.0, 9.0 + s * (k - 2));
    EXPECT_NEAR(always.id.tau()(0), ramped, 1e-12) << "solve " << k;
    expect_kkt_every_level(always.id, "always", k);
  }
}

TEST(TorqueRateLevel, OffIsTheExactOptimumAndForgettingDropsTheBound) {
  TwoJoints off(kInf), rated(1.5);
  for (TwoJoints* t : {&off, &rated}) ASSERT_TRUE(t->solve());
  off.set_u(1.0);
  rated.set_u(1.0);
  rated.id.forget_previous_torque();  // as if it were the first solve
  ASSERT_TRUE(off.solve());
  ASSERT_TRUE(rated.solve());
  EXPECT_NEAR(off.id.tau()(0), 3.0, 1e-12);
  EXPECT_NEAR(rated.id.tau()(0), 3.0, 1e-12);
  EXPECT_FALSE(rated.id.rate_engaged());
  // a NaN or negative step is an invalid input: the last good torque is kept
  rated.id.torque_step()(1) = -1.0;
  EXPECT_FALSE(rated.solve());
  EXPECT_EQ(rated.id.status(), HqpStatus::invalid_input);
  EXPECT_NEAR(rated.id.tau()(0), 3.0, 1e-12);
}

TEST(TorqueRateLevel, TheRateBoundedSolvesAllocateNothing) {
  TwoJoints rated(1.5);
  ASSERT_TRUE(rated.solve());
  long allocations = 0;
  {
    sotvsa::test::AllocationCounter counter;
    rated.set_u(1.0);
    for (int k = 0; k < 6; ++k) rated.solve();  // engaged (two solves each), then exact
    rated.id.rate_trigger() = RateTrigger::always;
    rated.set_u(kInf);
    for (int k = 0; k < 6; ++k) rated.solve();
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_NEAR(rated.id.tau()(0), 9.0, 1e-12);
}

}  // namespace
}  // namespace sotvsa::sot::test
