// The hierarchical QP (docs/hqp.md) against references that do not come from its code:
// exhaustive enumeration of active sets, the KKT conditions of every level, strict
// priority under changes of the lower levels, the equality-only torque hierarchy, and the
// failure statuses; then warm starts and the allocation count of a solve.
//
// Tolerances: the random problems are O(1) and well conditioned (Gaussian rows), so a
// solve's rounding is ~1e-13; 1e-8 on x and on the slacks leaves margin for the
// feasibility tolerance (1e-9) with which both the solver and the enumeration accept a
// bound, while a wrong active set gives errors of order 0.1.
#include "sot/math/hierarchical_qp.hpp"
#include "sot/math/torque_hierarchy.hpp"

#include "hqp_reference.hpp"

#include "allocation_counter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

namespace sotvsa::sot::test {
namespace {

const double kInf = std::numeric_limits<double>::infinity();

// n = 4: level 0 (1 equality, 2 rows), level 1 (3 rows), level 2 (2 rows), x = 0 last.
HqpProblem small_problem(std::mt19937& rng, bool hard0 = false) {
  HqpProblem p(4, {3, 3, 2, 4});
  fill_random_level(p.level(0), rng, 1);
  p.level(0).hard = hard0;
  fill_random_level(p.level(1), rng);
  fill_random_level(p.level(2), rng);
  fill_regularisation(p.level(3));
  return p;
}

// n = 10: level 0 (2 equalities, 6 rows), level 1 (10 rows), level 2 (8 rows), x = 0 last:
// enough bounds for a solve of several iterations (warm starts, the iteration cap).
HqpProblem medium_problem(std::mt19937& rng) {
  HqpProblem p(10, {6, 10, 8, 10});
  fill_random_level(p.level(0), rng, 2);
  fill_random_level(p.level(1), rng);
  fill_random_level(p.level(2), rng);
  fill_regularisation(p.level(3));
  return p;
}

TEST(Hqp, SmallProblemsEqualTheExhaustiveEnumerationOfActiveSets) {
  std::mt19937 rng(7);
  int with_slack = 0, with_active_bounds = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const HqpProblem p = small_problem(rng);
    HqpWorkspace ws(p);
    ASSERT_EQ(solve_hqp(p, ws), HqpStatus::optimal) << "trial " << trial;
    const EnumerationResult ref = enumerate_active_sets(p);
    ASSERT_GT(ref.feasible_sets, 0);
    const std::vector<double> got = level_objectives(p, ws.x);
    for (int k = 0; k < p.levels(); ++k) {
      EXPECT_NEAR(std::sqrt(got[static_cast<std::size_t>(k)]), std::sqrt(ref.objectives[static_cast<std::size_t>(k)]), 1e-8)
          << "trial " << trial << " level " << k;
      EXPECT_NEAR(ws.violation(k), std::sqrt(ref.objectives[static_cast<std::size_t>(k)]), 1e-8);
    }
    EXPECT_LT((ws.x - ref.x).norm(), 1e-8) << "trial " << trial << "\n" << ws.x.transpose() << "\n" << ref.x.transpose();
    with_slack += ref.objectives[1] > 1e-6 ? 1 : 0;
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < p.rows(k); ++i) {
        const double v = p.level(k).A.row(i).dot(ws.x);
        if (p.level(k).lower(i) < p.level(k).upper(i) &&
            (std::abs(v - p.level(k).lower(i)) < 1e-9 || std::abs(v - p.level(k).upper(i)) < 1e-9))
          ++with_active_bounds;
      }
  }
  // the trials exercise both violated levels and inequality rows held at a bound
  EXPECT_GT(with_slack, 20);
  EXPECT_GT(with_active_bounds, 40);
}

TEST(Hqp, DegenerateProblemsEqualTheEnumerationToo) {
  // rows repeated within and across levels (a bound repeated below, a task that repeats
  // a constraint with other bounds, two parallel rows in one level): dependent working
  // sets, ties in the ratio test and zero steps
  std::mt19937 rng(8);
  for (int trial = 0; trial < 60; ++trial) {
    HqpProblem p = small_problem(rng);
    p.level(1).A.row(0) = p.level(0).A.row(1);
    p.level(1).lower(0) = p.level(0).lower(1) + 0.1;
    p.level(1).upper(0) = kInf;
    p.level(2).A.row(0) = p.level(0).A.row(2);
    p.level(2).A.row(1) = -2.0 * p.level(2).A.row(0);
    p.level(2).lower(1) = -kInf;
    p.level(2).upper(1) = 0.5;
    HqpWorkspace ws(p);
    ASSERT_EQ(solve_hqp(p, ws), HqpStatus::optimal) << "trial " << trial;
    const EnumerationResult ref = enumerate_active_sets(p);
    for (int k = 0; k < p.levels(); ++k)
      EXPECT_NEAR(ws.violation(k), std::sqrt(ref.objectives[static_cast<std::size_t>(k)]), 1e-8)
          << "trial " << trial << " level " << k;
    EXPECT_LT((ws.x - ref.x).norm(), 1e-8) << "trial " << trial;
    ASSERT_EQ(solve_hqp(p, ws), HqpStatus::optimal);  // and warm
    EXPECT_LT((ws.x - ref.x).norm(), 1e-8) << "trial " << trial << " warm";
  }
}

TEST(Hqp, EveryLevelSatisfiesItsKktConditionsAtTheSolution) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 60; ++trial) {
    HqpProblem p(8, {4, 6, 5, 4, 8});
    fill_random_level(p.level(0), rng, 2);
    fill_random_level(p.level(1), rng);
    fill_random_level(p.level(2), rng);
    fill_random_level(p.level(3), rng);
    fill_regularisation(p.level(4));
    HqpWorkspace ws(p);
    ASSERT_EQ(solve_hqp(p, ws), HqpStatus::optimal) << "trial " << trial;
    for (int k = 0; k < p.levels(); ++k) {
      EXPECT_TRUE(kkt_holds(p, ws.x, k, 1e-8)) << "trial " << trial << " level " << k;
      EXPECT_TRUE(kkt_holds_nnls(p, ws.x, k, 1e-8)) << "trial " << trial << " level " << k << " (NNLS form)";
    }
  }
}

TEST(Hqp, KktCheckRejectsAPointThatIsNotOptimal) {  // the reference can fail
  std::mt19937 rng(12);
  int rejected = 0, rejected_nnls = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const HqpProblem p = small_problem(rng);
    HqpWorkspace ws(p);
    ASSERT_EQ(solve_hqp(p, ws), HqpStatus::optimal);
    const VectorXd moved = ws.x + 0.05 * VectorXd::Ones(4);
    bool all = true, all_nnls = true;
    for (int k = 0; k < p.levels(); ++k) {
      all = all && kkt_holds(p, moved, k, 1e-8);
      all_nnls = all_nnls && kkt_holds_nnls(p, moved, k, 1e-8);
    }
    rejected += all ? 0 : 1;
    rejected_nnls += all_nnls ? 0 : 1;
  }
  EXPECT_EQ(rejected, 20);
  EXPECT_EQ(rejected_nnls, 20);  // the NNLS form of the check (for many active rows) too
}

TEST(Hqp, ALowerLevelNeverChangesTheSlacksOfTheLevelsAbove) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 50; ++trial) {
    HqpProblem top(6, {4, 5, 6});
    fill_random_level(top.level(0), rng, 1);
    fill_random_level(top.level(1), rng);
    fill_regularisation(top.level(2));
    HqpWorkspace ws_top(top);
    ASSERT_EQ(solve_hqp(top, ws_top), HqpStatus::optimal);
    // the same two levels, then two new ones of inequalities, then the regularisation
    HqpProblem more(6, {4, 5, 6, 5, 6});
    for (int k = 0; k < 2; ++k) more.level(k) = top.level(k);
    for (int variant = 0; variant < 3; ++variant) {
      fill_random_level(more.level(2), rng, variant, 3.0);
      fill_random_level(more.level(3), rng, 0, 3.0);
      fill_regularisation(more.level(4));
      HqpWorkspace ws(more);
      ASSERT_EQ(solve_hqp(more, ws), HqpStatus::optimal);
      for (int k = 0; k < 2; ++k)
        EXPECT_NEAR(ws.violation(k), ws_top.violation(k), 1e-9) << "trial " << trial << " level " << k;
      // and the rows the top levels froze keep their values
      for (int k = 0; k < 2; ++k)
        for (int i = 0; i < top.rows(k); ++i) {
          const double v_top = top.level(k).A.row(i).dot(ws_top.x), v = more.level(k).A.row(i).dot(ws.x);
          if (std::abs(box_distance(v_top, top.level(k).lower(i), top.level(k).upper(i))) > 1e-6) {
            EXPECT_NEAR(v, v_top, 1e-8);
          }
          EXPECT_GE(v, top.level(k).lower(i) - std::max(0.0, top.level(k).lower(i) - v_top) - 1e-8);
          EXPECT_LE(v, top.level(k).upper(i) + std::max(0.0, v_top - top.level(k).upper(i)) + 1e-8);
        }
    }
  }
}

TEST(Hqp, EqualitiesOnlyGiveTheTorqueHierarchy) {
  std::mt19937 rng(17);
  const int na = 12;
  const std::vector<int> sizes{4, 3, 8};  // the last level cannot be met: 15 rows > 12 - 7
  for (int trial = 0; trial < 30; ++trial) {
    TorqueHierarchy th(na, sizes);
    HqpProblem p(na, {4, 3, 8, na});
    for (int k = 0; k < 3; ++k) {
      TaskLevel& t = th.level(k);
      t.G = random_matrix_hqp(sizes[static_cast<std::size_t>(k)], na, rng);
      t.mu = random_matrix_hqp(sizes[static_cast<std::size_t>(k)], 1, rng);
      t.ddx_ref = random_matrix_hqp(sizes[static_cast<std::size_t>(k)], 1, rng);
      p.level(k).A = t.G;
      p.level(k).lower = p.level(k).upper = t.ddx_ref - t.mu;
    }
    if (trial % 3 == 0) {  // a rank-deficient level
      th.level(1).G.row(2) = th.level(1).G.row(0) + th.level(0).G.row(1);
      p.level(1).A = th.level(1).G;
    }
    fill_regularisation(p.level(3));  // min |tau|: Moore-Penrose
    ASSERT_TRUE(th.solve());
    HqpWorkspace ws(p);
    ASSERT_EQ(solve_hqp(p, ws), HqpStatus::optimal);
    EXPECT_LT((ws.x - th.tau()).norm(), 1e-9 * (1.0 + th.tau().norm())) << "trial " << trial;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(ws.violation(k), th.level(k).residual_norm, 1e-9);
  }
}

TEST(Hqp, AnInfeasibleHardLevelIsNamedAndTheLeastViolatingSolutionReturned) {
  HqpProblem q(3, {3, 2, 1, 3});
  q.level(0).A.setIdentity();  // level 0: a box that holds
  q.level(0).lower.setConstant(-5);
  q.level(0).upper.setConstant(5);
  q.level(0).hard = true;
  // level 1, hard: x0 >= 1 and (another row) x0 <= 0 cannot both hold
  q.level(1).hard = true;
  q.level(1).A << 1, 0, 0, 1, 0, 0;
  q.level(1).lower << 1, -kInf;
  q.level(1).upper << kInf, 0;
  q.level(2).A << 0, 1, 0;  // a task below: x1 = 3
  q.level(2).lower << 3;
  q.level(2).upper << 3;
  fill_regularisation(q.level(3));
  HqpWorkspace ws(q);
  EXPECT_EQ(solve_hqp(q, ws), HqpStatus::infeasible);
  EXPECT_EQ(ws.failed_level, 1);
  EXPECT_NEAR(ws.x(0), 0.5, 1e-12);  // least squares of the two violations
  EXPECT_NEAR(ws.violation(1), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(ws.x(1), 3.0, 1e-12);  // the levels below are still solved
  EXPECT_NEAR(ws.x(2), 0.0, 1e-12);
  EXPECT_EQ(ws.violation(0), 0.0);
  // the last good solution is that of the last optimal solve: none yet
  EXPECT_EQ(ws.x_last_good.norm(), 0.0);
}

TEST(Hqp, AWarmStartGivesTheSameSolutionInFewerIterations) {
  std::mt19937 rng(19);
  long cold_total = 0, warm_total = 0;
  for (int trial = 0; trial < 40; ++trial) {
    HqpProblem p = medium_problem(rng);
    HqpWorkspace warm(p);
    ASSERT_EQ(solve_hqp(p, warm), HqpStatus::optimal);
    const VectorXd x1 = warm.x;
    const int cold_same = warm.iterations;
    ASSERT_EQ(solve_hqp(p, warm), HqpStatus::optimal);  // same problem again
    EXPECT_LT((warm.x - x1).norm(), 1e-10);
    EXPECT_LT(warm.iterations, cold_same);
    // a moving problem: the bounds drift a little, as from one control tick to the next
    for (int k = 0; k < 3; ++k) {
      p.level(k).lower.array() += 0.01;
      p.level(k).upper.array() += 0.01;
    }
    HqpWorkspace cold(p);
    cold.settings.warm_start = false;
    ASSERT_EQ(solve_hqp(p, cold), HqpStatus::optimal);
    ASSERT_EQ(solve_hqp(p, warm), HqpStatus::optimal);
    EXPECT_LT((warm.x - cold.x).norm(), 1e-9 * (1 + cold.x.norm())) << "trial " << trial;
    cold_total += cold.iterations;
    warm_total += warm.iterations;
  }
  EXPECT_LT(warm_total, cold_total);
  std::printf("moving problems: %ld iterations cold, %ld warm\n", cold_total, warm_total);
}

// The kept factorisations (docs/hqp.md sec. 6.5: projections Z' a_r kept while Z holds,
// M Q updated by the reflector of each bound that enters) against the same solver recomputing each from scratch, over
// sequences of moving problems whose active sets change from one solve to the next (rows
// enter, leave, switch sides; a bound jumps away and back), warm as a control loop runs them,
// and against a cold solve.
TEST(Hqp, KeptFactorisationsEqualFreshOnesOverRandomActiveSetSequences) {
  std::mt19937 rng(41);
  std::normal_distribution<double> nd(0.0, 1.0);
  long steps = 0, solves = 0, changed = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const int n = 16;
    HqpProblem p(n, {8, 14, 3, 12, n});
    fill_random_level(p.level(0), rng, 3);
    p.level(0).hard = true;
    fill_random_level(p.level(1), rng);
    p.level(1).hard = true;
    fill_random_level(p.level(2), rng, 2);
    fill_random_level(p.level(3), rng, 4);
    fill_regularisation(p.level(4));
    HqpWorkspace kept(p), fresh(p), cold(p);
    fresh.settings.reuse_factorisations = false;
    cold.settings.warm_start = false;
    std::vector<HqpRowState> last;
    double reopened = kInf;
    for (int tick = 0; tick < 20; ++tick) {
      for (int k = 0; k < 4; ++k) {  // the rows and bounds move, as from one tick to the next
        HqpLevel& L = p.level(k);
        for (int i = 0; i < L.A.rows(); ++i) {
          L.A.row(i) += 0.01 * random_matrix_hqp(1, n, rng);
          const double d = 0.05 * nd(rng);
          if (std::isfinite(L.lower(i))) L.lower(i) += d;
          if (std::isfinite(L.upper(i))) L.upper(i) += d;
        }
      }
      if (tick == 8) {  // a bound opened far away, and back 4 ticks later
        reopened = p.level(1).upper(0);
        p.level(1).upper(0) = 1e3;
      }
      if (tick == 12) p.level(1).upper(0) = std::max(reopened, p.level(1).lower(0));
      const HqpStatus sk = solve_hqp(p, kept), sf = solve_hqp(p, fresh), sc = solve_hqp(p, cold);
      ASSERT_EQ(sk, sf) << "trial " << trial << " tick " << tick;
      ASSERT_EQ(sk, sc) << "trial " << trial << " tick " << tick;
      const double tol = 1e-9 * (1.0 + fresh.x.norm());
      EXPECT_LT((kept.x - fresh.x).norm(), tol) << "trial " << trial << " tick " << tick;
      EXPECT_LT((kept.x - cold.x).norm(), tol) << "trial " << trial << " tick " << tick;
      for (int k = 0; k < p.levels(); ++k)
        EXPECT_NEAR(kept.violation(k), fresh.violation(k), 1e-9 * (1.0 + fresh.violation(k)));
      steps += kept.iterations - p.levels();
      ++solves;
      if (!last.empty() && last != kept.active_set) ++changed;
      last = kept.active_set;
    }
  }
  // the sequences do exercise the updates: the active set changes on a third of the solves
  // or more (measured: 211 of 480) and the steps beyond one per level are many (2249)
  EXPECT_GT(changed, solves / 3);
  EXPECT_GT(steps, solves);
  std::printf("%ld solves, %ld with a new active set, %ld steps beyond one per level\n", solves, changed, steps);
}

TEST(Hqp, TheIterationCapIsReportedAndTheLastGoodSolutionKept) {
  std::mt19937 rng(23);
  HqpProblem p = medium_problem(rng);
  HqpWorkspace ws(p);
  ASSERT_EQ(solve_hqp(p, ws), HqpStatus::optimal);
  const VectorXd good = ws.x;
  ASSERT_GT(ws.iterations, 4);
  ws.reset();
  ws.settings.max_iterations = 3;
  EXPECT_EQ(solve_hqp(p, ws), HqpStatus::iteration_limit);
  EXPECT_GE(ws.failed_level, 0);
  EXPECT_EQ(ws.x_last_good, good);
  EXPECT_GT((ws.x - good).norm(), 1e-6);  // what it reached is not the optimum
}

// A hard bound whose row is dependent on the frozen rows within the rank threshold:
// x_0 = 0 (an equality) and x_0 + 1e-11 x_1 >= 0, then x_1 = -1. At the rank threshold
// (1e-10 of the row's norm) the bound is x_0 >= 0, which the equality holds: the closed
// form is x = (0, -1), the bound off by 1e-11, inside the feasibility tolerance. Its slope
// along the step (-1e-11) still passed the ratio test, and a bound that cannot enter the
// working set stopped every step at alpha = 0, to the iteration cap (the jump's release
// with the torque-rate level, docs/hqp.md sec. 6.17).
TEST(Hqp, ABoundDependentWithinTheRankThresholdStopsNoStep) {
  HqpProblem p(2, {2, 1});
  HqpLevel& hard = p.level(0);
  hard.hard = true;
  hard.A << 1.0, 0.0, 1.0, 1e-11;
  hard.lower << 0.0, 0.0;
  hard.upper << 0.0, kInf;
  p.level(1).A << 0.0, 1.0;
  p.level(1).lower << -1.0;
  p.level(1).upper << -1.0;
  for (const bool warm : {false, true}) {
    HqpWorkspace ws(p);
    if (warm) {
      ASSERT_EQ(solve_hqp(p, ws), HqpStatus::optimal);
    }
    ASSERT_EQ(solve_hqp(p, ws), HqpStatus::optimal) << (warm ? "warm" : "cold");
    EXPECT_LT((ws.x - Eigen::Vector2d(0.0, -1.0)).norm(), 1e-12);
    EXPECT_LE(ws.iterations, 4);
    EXPECT_GE(hard.A.row(1).dot(ws.x), -ws.settings.feasibility_tolerance);
  }
}

TEST(Hqp, InvalidInputIsReported) {
  HqpProblem p(2, {2});
  p.level(0).A.setIdentity();
  p.level(0).lower << 1, 2;
  p.level(0).upper << 0, 3;  // crossed
  HqpWorkspace ws(p);
  EXPECT_EQ(solve_hqp(p, ws), HqpStatus::invalid_input);
  EXPECT_EQ(ws.failed_level, 0);
  p.level(0).upper << 2, std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solve_hqp(p, ws), HqpStatus::invalid_input);
  p.level(0).upper << 2, 3;
  EXPECT_EQ(solve_hqp(p, ws), HqpStatus::optimal);
  HqpProblem other(3, {2});  // a workspace made for other sizes
  EXPECT_EQ(solve_hqp(other, ws), HqpStatus::invalid_input);
  EXPECT_EQ(ws.failed_level, -1);
}

TEST(Hqp, ASolveAllocatesNothing) {
  std::mt19937 rng(29);
  HqpProblem p = medium_problem(rng);
  HqpProblem deficient = p;  // rank-deficient objective rows: the second QR
  deficient.level(2).A.row(3) = deficient.level(2).A.row(1);
  deficient.level(2).A.row(4) = deficient.level(2).A.row(1);
  HqpWorkspace ws(p), wd(deficient);
  long allocations = 0;
  int statuses_ok = 0;
  {
    sotvsa::test::AllocationCounter counter;
    statuses_ok += solve_hqp(p, ws) == HqpStatus::optimal;  // cold
    p.level(1).lower.array() += 0.01;
    statuses_ok += solve_hqp(p, ws) == HqpStatus::optimal;  // warm
    ws.reset();
    ws.settings.max_iterations = 2;
    statuses_ok += solve_hqp(p, ws) == HqpStatus::iteration_limit;
    statuses_ok += solve_hqp(deficient, wd) == HqpStatus::optimal;
    allocations = counter.count();
  }
  EXPECT_EQ(statuses_ok, 4);
  EXPECT_EQ(allocations, 0);
}

}  // namespace
}  // namespace sotvsa::sot::test
