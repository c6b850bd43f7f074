// The strict torque hierarchy (docs/wholebody.md sec. 3, 4, 6) on random systems, na = 12,
// nv = 18, for the three support models, 11 seeds x 10 systems each, against independent
// references: the KKT forward dynamics, a lexicographic least-squares cascade on stacked
// constraints, Khatib's closed form, and the damped least-squares formula.
//
// Tolerances are relative to 1 + |G| |tau| (the size of the terms that cancel in
// G tau + mu - e*), as in the doc: the rounding of a solve is eps times that, amplified by
// the condition of the levels (up to ~1e3 here), so 1e-10 leaves margin while a wrong
// recursion (a missing G_i tau_{i-1}, a relative threshold, a leaking damped level) gives
// errors of order 1.
#include "sot/math/whole_body_inverse_dynamics.hpp"

#include "measured.hpp"
#include "message_of.hpp"
#include "random_systems.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>

namespace sotvsa::sot::test {
namespace {

using ::sotvsa::test::message_of;
using ::sotvsa::test::report;
using ::sotvsa::test::worst_below;


struct Problem {
  System sys;
  std::vector<MatrixXd> J;
  std::vector<VectorXd> a, e;
};

// Task sizes that leave the last level partly infeasible: a 6-D foot (or 4 corners)
// leaves 12 directions of acceleration, two feet leave 6.
std::vector<int> task_sizes(Support s) { return s == Support::two_feet ? std::vector<int>{3, 2, 4} : std::vector<int>{4, 3, 8}; }

Problem random_problem(Support s, std::mt19937& rng) {
  Problem p;
  p.sys = random_system(s, rng);
  for (int m : task_sizes(s)) {
    p.J.push_back(random_matrix(m, p.sys.nv, rng));
    p.a.push_back(random_vector(m, rng));
    p.e.push_back(random_vector(m, rng, 3.0));
  }
  // Level 2 repeats a row of level 1 with another reference: a rank-deficient, conflicting
  // row that the absolute threshold must drop (it has no freedom left).
  p.J[1].row(0) = p.J[0].row(1);
  p.a[1](0) = p.a[0](1);
  return p;
}

struct Options {
  Metric metric = Metric::moore_penrose;
  int levels = -1;  // all
  std::vector<double> damping;
  std::vector<std::pair<double, double>> variable_damping;  // (lambda_max, threshold) per level
  MatrixXd W;
  double rank_threshold = HierarchySettings{}.rank_threshold;
};

std::unique_ptr<WholeBodyInverseDynamics> solve(const Problem& p, const Options& o = {}) {
  const int n = o.levels < 0 ? static_cast<int>(p.J.size()) : o.levels;
  std::vector<int> sizes;
  for (int i = 0; i < n; ++i) sizes.push_back(static_cast<int>(p.J[static_cast<std::size_t>(i)].rows()));
  HierarchySettings hs;
  hs.metric = o.metric;
  hs.rank_threshold = o.rank_threshold;
  auto id = std::make_unique<WholeBodyInverseDynamics>(p.sys.nv, p.sys.na, static_cast<int>(p.sys.Js.rows()), sizes, hs);
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    id->task(i).J = p.J[k];
    id->task(i).drift = p.a[k];
    id->task(i).ddx_ref = p.e[k];
    if (k < o.damping.size()) id->set_damping(i, o.damping[k]);
    if (k < o.variable_damping.size()) id->set_variable_damping(i, o.variable_damping[k].first, o.variable_damping[k].second);
  }
  if (o.W.size()) id->weight() = o.W;
  EXPECT_TRUE(id->solve(p.sys.A, p.sys.b, p.sys.Js, p.sys.as));
  return id;
}

// A random problem cut to its first two levels (level 2 then shaped by the test).
Problem two_level_problem(Support s, std::mt19937& rng) {
  Problem p = random_problem(s, rng);
  p.J.resize(2);
  p.a.resize(2);
  p.e.resize(2);
  return p;
}

// An orthonormal basis of ker G, from an SVD (not the solver's decomposition).
MatrixXd kernel_basis(const MatrixXd& G) {
  Eigen::JacobiSVD<MatrixXd> svd(G, Eigen::ComputeFullV);
  return svd.matrixV().rightCols(G.cols() - svd.rank());
}

// Level 2's damped least-squares step inside ker G_1 (basis N): N y with
// y = argmin |X y - r|^2 + lambda^2 |y|^2, X = G_2 N (the step N y is independent of
// which orthonormal basis).
VectorXd damped_step(const MatrixXd& N, const MatrixXd& G2, const VectorXd& r, double lambda2) {
  const MatrixXd X = G2 * N;
  return N * (X.transpose() * X + lambda2 * MatrixXd::Identity(X.cols(), X.cols())).ldlt().solve(X.transpose() * r);
}

// 1 + |G_i| |tau|, the scale of level i's acceleration balance.
double scale(const WholeBodyInverseDynamics& id, int i) {
  return 1.0 + id.hierarchy().level(i).G.norm() * id.tau().norm();
}

template <class F>
void for_each_problem(F&& f) {
  for_each_random(2000, random_problem, f);
}

TEST(TorqueHierarchy, ForwardDynamicsReproducesTheFirstTaskWithTheSupportsStill) {
  double worst_task = 0, worst_contact = 0;
  for (Metric m : {Metric::moore_penrose, Metric::support_consistent}) {
    for_each_problem([&](Support, const Problem& p, std::mt19937&) {
      Options o;
      o.metric = m;
      const auto id = solve(p, o);
      const Kkt fd = kkt_forward_dynamics(p.sys.A, p.sys.b, p.sys.Js, p.sys.as, id->tau());
      worst_task = std::max(worst_task, (p.J[0] * fd.qdd + p.a[0] - p.e[0]).norm() / scale(*id, 0));
      worst_contact = std::max(worst_contact, (p.sys.Js * fd.qdd + p.sys.as).norm() / scale(*id, 0));
      // and the solver's own monitoring outputs are that forward dynamics
      worst_contact = std::max(worst_contact, (id->qdd() - fd.qdd).norm() / scale(*id, 0));
    });
  }
  EXPECT_TRUE(worst_below("forward dynamics: task 1", worst_task, 1e-10));
  EXPECT_TRUE(worst_below("forward dynamics: support acceleration", worst_contact, 1e-10));
}

TEST(TorqueHierarchy, ALowerTaskNeverChangesTheResidualOfAHigherOne) {
  double worst = 0;
  for_each_problem([&](Support, const Problem& p, std::mt19937&) {
    const auto all = solve(p);
    for (int k = 1; k < static_cast<int>(p.J.size()); ++k) {
      Options o;
      o.levels = k;
      const auto part = solve(p, o);
      for (int i = 0; i < k; ++i) {
        const double s = std::max(scale(*all, i), scale(*part, i));
        worst = std::max(worst, (all->task_acceleration(i) - part->task_acceleration(i)).norm() / s);
        worst = std::max(worst, std::abs(all->residual_norm(i) - part->residual_norm(i)) / s);
      }
    }
  });
  EXPECT_TRUE(worst_below("strict priority: change of a higher level", worst, 1e-10));
}

TEST(TorqueHierarchy, EqualsTheLexicographicMinimumNormLeastSquaresSolution) {
  double worst = 0, worst_res = 0;
  for_each_problem([&](Support, const Problem& p, std::mt19937&) {
    const auto id = solve(p);
    std::vector<MatrixXd> G;
    std::vector<VectorXd> r;
    for (int i = 0; i < id->tasks(); ++i) {
      G.push_back(id->hierarchy().level(i).G);
      r.push_back(id->task(i).ddx_ref - id->hierarchy().level(i).mu);
    }
    const VectorXd ref = lexicographic_least_squares(G, r);
    worst = std::max(worst, (id->tau() - ref).norm() / (1.0 + ref.norm()));
    for (int i = 0; i < id->tasks(); ++i)
      worst_res = std::max(worst_res, std::abs(id->residual_norm(i) - (G[static_cast<std::size_t>(i)] * ref - r[static_cast<std::size_t>(i)]).norm()) / scale(*id, i));
  });
  // tau itself: its error is eps times the condition of the levels (<= ~1e3 here)
  EXPECT_TRUE(worst_below("vs lexicographic LS: tau (relative)", worst, 1e-10));
  EXPECT_TRUE(worst_below("vs lexicographic LS: residuals", worst_res, 1e-10));
}

TEST(TorqueHierarchy, LevelsWhoseFreedomIsUsedUpOnlyReportTheirResidual) {
  std::mt19937 rng(5);
  Problem p = random_problem(Support::two_feet, rng);
  // level 1 takes all 6 directions two feet leave; levels 2 and 3 get nothing
  p.J[0] = random_matrix(6, p.sys.nv, rng);
  p.a[0] = random_vector(6, rng);
  p.e[0] = random_vector(6, rng);
  Options one;
  one.levels = 1;
  const auto first = solve(p, one);
  p.J[1].row(0) = random_matrix(1, p.sys.nv, rng);
  const auto all = solve(p);
  EXPECT_EQ(all->hierarchy().level(0).rank, 6);
  EXPECT_EQ(all->hierarchy().level(1).rank, 0);
  EXPECT_EQ(all->hierarchy().level(2).rank, 0);
  // Moore-Penrose keeps the 6 internal torques of the double support free (they
  // accelerate nothing); the support-consistent metric has none left.
  EXPECT_EQ(all->hierarchy().free_dimension(), 6);
  EXPECT_LT((all->tau() - first->tau()).norm(), 1e-12 * (1 + first->tau().norm()));
  EXPECT_GT(all->residual_norm(1), 1e-3);
  Options phi;
  phi.metric = Metric::support_consistent;
  const auto sc = solve(p, phi);
  EXPECT_EQ(sc->hierarchy().free_dimension(), 0);
  EXPECT_EQ(sc->hierarchy().level(1).rank, 0);
}

// A lower task that repeats a higher one with another reference has no freedom: its
// projection is rounding noise (~1e-16 |G|), which the absolute threshold drops. A
// threshold relative to the projected matrix would invert that noise (|tau| ~ 1e16).
TEST(TorqueHierarchy, TheAbsoluteThresholdDoesNotInvertTheNoiseOfARepeatedTask) {
  double worst = 0;
  for (Support sup : kSupports) {
    std::mt19937 rng(6000 + static_cast<int>(sup));
    Problem p = random_problem(sup, rng);
    p.J[1] = p.J[0].topRows(3);
    p.a[1] = p.a[0].head(3);
    p.e[1] = p.e[0].head(3) + VectorXd::Ones(3);
    Options one;
    one.levels = 1;
    const auto first = solve(p, one);
    Options two;
    two.levels = 2;
    const auto both = solve(p, two);
    EXPECT_EQ(both->hierarchy().level(1).rank, 0);
    worst = std::max(worst, (both->tau() - first->tau()).norm() / (1 + first->tau().norm()));
  }
  EXPECT_LT(worst, 1e-12);
}

// Fixed base, no support: B = A^-1, and with the metric Phi = A^-1 the hierarchy's first
// level is Khatib's operational-space control tau = J' Lambda (e* - Jdot qd + J A^-1 b).
TEST(TorqueHierarchy, FixedBaseWithTheSupportConsistentMetricIsKhatibsOperationalSpaceControl) {
  double worst = 0;
  for (int seed = 0; seed < 20; ++seed) {
    std::mt19937 rng(3000 + seed);
    const int n = 7;
    const MatrixXd R = random_matrix(n, n, rng);
    const MatrixXd A = R * R.transpose() / n + 0.2 * MatrixXd::Identity(n, n);
    const VectorXd b = random_vector(n, rng, 5.0);
    const MatrixXd J = random_matrix(6, n, rng);
    const VectorXd a = random_vector(6, rng), e = random_vector(6, rng, 3.0);
    HierarchySettings hs;
    hs.metric = Metric::support_consistent;
    WholeBodyInverseDynamics id(n, n, 0, {6}, hs);
    id.task(0).J = J;
    id.task(0).drift = a;
    id.task(0).ddx_ref = e;
    ASSERT_TRUE(id.solve(A, b, MatrixXd(0, n), VectorXd(0)));
    const MatrixXd Ainv = A.inverse();
    const MatrixXd Lambda = (J * Ainv * J.transpose()).inverse();
    const VectorXd khatib = J.transpose() * Lambda * (e - a + J * Ainv * b);
    worst = std::max(worst, (id.tau() - khatib).norm() / (1 + khatib.norm()));
  }
  EXPECT_TRUE(worst_below("Khatib special case", worst, 1e-10));
}

// A level-2 row within 1e-7 of a level-1 row (the doc's example, with its threshold 1e-10
// so that the tiny projected singular value counts as rank): undamped, it is inverted
// (|tau| ~ 1e7); damped with lambda = 1e-2 the update is bounded by
// |r| / (2 lambda), it is the damped least-squares step, and level 1 stays exact.
TEST(TorqueHierarchy, ADampedLevelIsBoundedAndLeavesTheHigherLevelExact) {
  double worst_ref = 0, worst_top = 0, smallest_ratio = 1e300;
  for (Support sup : kSupports) {
    for (int seed = 0; seed < kSeeds; ++seed) {
      std::mt19937 rng(4000 + seed);
      Problem p = two_level_problem(sup, rng);
      p.J[1].row(0) = p.J[0].row(0) + 1e-7 * random_matrix(1, p.sys.nv, rng);
      Options undamped;
      undamped.rank_threshold = 1e-10;
      const auto raw = solve(p, undamped);
      Options damped;
      damped.damping = {0.0, 1e-2};
      damped.rank_threshold = 1e-10;
      const auto id = solve(p, damped);
      Options top;
      top.levels = 1;
      const auto first = solve(p, top);
      smallest_ratio = std::min(smallest_ratio, raw->tau().norm() / id->tau().norm());
      const TaskLevel& l2 = id->hierarchy().level(1);
      const VectorXd r2 = p.e[1] - (l2.mu + l2.G * first->tau());
      EXPECT_LE((id->tau() - first->tau()).norm(), r2.norm() / (2 * 1e-2) * (1 + 1e-12));
      worst_top = std::max(worst_top, (id->task_acceleration(0) - first->task_acceleration(0)).norm() / scale(*id, 0));
      const MatrixXd N = kernel_basis(id->hierarchy().level(0).G);
      const VectorXd expected = first->tau() + damped_step(N, l2.G, r2, 1e-4);
      worst_ref = std::max(worst_ref, (id->tau() - expected).norm() / (1 + expected.norm()));
    }
  }
  report("damped level: smallest |tau undamped| / |tau damped|", smallest_ratio);
  EXPECT_GT(smallest_ratio, 1e3);
  EXPECT_TRUE(worst_below("damped level: level 1 change", worst_top, 1e-10));
  EXPECT_TRUE(worst_below("damped level: vs damped LS", worst_ref, 1e-9));
}

// Variable damping (doc sec. 6): nothing away from singularities; near one, the damped
// least-squares step with lambda^2 = (1 - (s_min/eps_s)^2) lambda_max^2, s_min from an
// independent SVD of G_2 N (N an orthonormal basis of ker G_1).
TEST(TorqueHierarchy, VariableDampingActsOnlyNearASingularity) {
  double worst_far = 0, worst_near = 0;
  for (Support sup : kSupports) {
    for (int seed = 0; seed < kSeeds; ++seed) {
      std::mt19937 rng(7000 + seed);
      Problem p = two_level_problem(sup, rng);
      p.J[1].row(0) = random_matrix(1, p.sys.nv, rng);  // well conditioned
      Options plain;
      const auto raw = solve(p, plain);
      Options var;
      var.variable_damping = {{0, 0}, {1e-2, 1e-4}};
      const auto far = solve(p, var);
      EXPECT_EQ(far->hierarchy().level(1).applied_damping, 0.0);
      worst_far = std::max(worst_far, (far->tau() - raw->tau()).norm() / (1 + raw->tau().norm()));

      p.J[1].row(0) = p.J[0].row(0) + 1e-7 * random_matrix(1, p.sys.nv, rng);  // near singular
      var.rank_threshold = 1e-10;
      const auto near = solve(p, var);
      Options top;
      top.levels = 1;
      const auto first = solve(p, top);
      const TaskLevel& l2 = near->hierarchy().level(1);
      const MatrixXd N = kernel_basis(near->hierarchy().level(0).G);
      const double smin = Eigen::JacobiSVD<MatrixXd>(l2.G * N).singularValues().minCoeff();
      ASSERT_LT(smin, 1e-4);
      const double lambda2 = (1 - (smin / 1e-4) * (smin / 1e-4)) * 1e-4;
      EXPECT_NEAR(l2.applied_damping, std::sqrt(lambda2), 1e-6 * std::sqrt(lambda2));
      const VectorXd r2 = p.e[1] - (l2.mu + l2.G * first->tau());
      const VectorXd expected = first->tau() + damped_step(N, l2.G, r2, lambda2);
      worst_near = std::max(worst_near, (near->tau() - expected).norm() / (1 + expected.norm()));
    }
  }
  EXPECT_TRUE(worst_below("variable damping: away from singularities", worst_far, 1e-14));
  EXPECT_TRUE(worst_below("variable damping: near one vs damped LS", worst_near, 1e-9));
}

// Levels 2 and 3 damped (and rank deficient): level 1 is exactly what it is alone, and
// level 2 what it is without level 3.
TEST(TorqueHierarchy, DampedLowerLevelsDoNotLeakIntoHigherOnes) {
  double worst = 0;
  for_each_problem([&](Support, const Problem& p, std::mt19937&) {
    Options o;
    o.damping = {0.0, 0.3, 0.5};
    const auto all = solve(p, o);
    Options o1 = o;
    o1.levels = 1;
    const auto first = solve(p, o1);
    Options o2 = o;
    o2.levels = 2;
    const auto two = solve(p, o2);
    worst = std::max(worst, (all->task_acceleration(0) - first->task_acceleration(0)).norm() / scale(*all, 0));
    worst = std::max(worst, (all->task_acceleration(1) - two->task_acceleration(1)).norm() / scale(*all, 1));
  });
  EXPECT_TRUE(worst_below("damped levels 2-3: leak", worst, 1e-10));
}

// The metric picks which torque; the accelerations of every level are the same for
// Moore-Penrose, the support-consistent Phi and a random SPD W.
TEST(TorqueHierarchy, TaskAccelerationsDoNotDependOnTheMetric) {
  double worst = 0;
  for_each_problem([&](Support, const Problem& p, std::mt19937& rng) {
    const auto mp = solve(p);
    Options phi;
    phi.metric = Metric::support_consistent;
    const auto sc = solve(p, phi);
    Options w;
    w.metric = Metric::weighted;
    const MatrixXd R = random_matrix(p.sys.na, p.sys.na, rng);
    w.W = R * R.transpose() / p.sys.na + 0.1 * MatrixXd::Identity(p.sys.na, p.sys.na);
    const auto wt = solve(p, w);
    for (int i = 0; i < mp->tasks(); ++i) {
      const double s = std::max({scale(*mp, i), scale(*sc, i), scale(*wt, i)});
      worst = std::max({worst, (mp->task_acceleration(i) - sc->task_acceleration(i)).norm() / s,
                        (mp->task_acceleration(i) - wt->task_acceleration(i)).norm() / s});
    }
  });
  EXPECT_TRUE(worst_below("metric independence", worst, 1e-9));
}

// The support-consistent torque minimises tau' Phi tau and has no component in ker Phi.
TEST(TorqueHierarchy, TheSupportConsistentTorqueHasNoInternalPart) {
  std::mt19937 rng(11);
  const Problem p = random_problem(Support::two_feet, rng);
  Options phi;
  phi.metric = Metric::support_consistent;
  const auto id = solve(p, phi);
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(id->contact().Phi());
  EXPECT_LT((es.eigenvectors().leftCols(6).transpose() * id->tau()).norm(), 1e-10 * id->tau().norm());
}

TEST(TorqueHierarchy, ANonFiniteInputFailsTheSolveAndKeepsTheLastTorque) {
  std::mt19937 rng(13);
  const Problem p = random_problem(Support::one_foot, rng);
  auto id = solve(p);
  const VectorXd good = id->tau();
  const VectorXd good_ddx = id->task_acceleration(1);
  const double good_residual = id->residual_norm(1);
  id->task(1).drift(0) = std::nan("");
  EXPECT_FALSE(id->solve(p.sys.A, p.sys.b, p.sys.Js, p.sys.as));
  EXPECT_EQ(id->tau(), good);
  EXPECT_TRUE(id->tau().allFinite());
  // A NaN in a Jacobian too (it would otherwise make the level's rank threshold NaN, the
  // level rank 0, and the solve "succeed" with the level silently dropped).
  id->task(1).drift(0) = 0.0;
  id->task(1).J(0, 0) = std::nan("");
  EXPECT_FALSE(id->solve(p.sys.A, p.sys.b, p.sys.Js, p.sys.as));
  EXPECT_EQ(id->tau(), good);
  id->task(1).J(0, 0) = 0.0;
  id->task(0).ddx_ref(0) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(id->solve(p.sys.A, p.sys.b, p.sys.Js, p.sys.as));
  EXPECT_EQ(id->tau(), good);
  // The task outputs still describe the held torque, not the failed attempt.
  EXPECT_EQ(id->task_acceleration(1), good_ddx);
  EXPECT_EQ(id->residual_norm(1), good_residual);
}

// The hierarchy itself refuses a non-finite level, also one past the last freedom (which
// would only report its residual, so its NaN would never reach tau).
TEST(TorqueHierarchy, ANonFiniteLevelFailsTheSolveEvenWithNoFreedomLeft) {
  TorqueHierarchy h(3, {3, 2});
  h.level(0).G = MatrixXd::Identity(3, 3);  // uses all three torques
  h.level(0).mu.setZero();
  h.level(0).ddx_ref = VectorXd::Ones(3);
  h.level(1).G = MatrixXd::Ones(2, 3);
  h.level(1).mu.setZero();
  h.level(1).ddx_ref.setZero();
  ASSERT_TRUE(h.solve());
  EXPECT_EQ(h.free_dimension(), 0);
  h.level(1).G(1, 2) = std::nan("");
  EXPECT_FALSE(h.solve());
  h.level(1).G(1, 2) = 1.0;
  h.level(1).mu(0) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(h.solve());
}

TEST(TorqueHierarchy, BadSizesAtSetupSayWhichAndHowBig) {
  const auto message = [](auto&& make) { return message_of<std::invalid_argument>(make); };
  EXPECT_NE(message([] { TorqueHierarchy(0, {3}); }).find("na (torques) must be >= 1, got 0"), std::string::npos);
  EXPECT_NE(message([] { TorqueHierarchy(12, {3, 0}); }).find("task 1 must have >= 1 row, got 0"), std::string::npos);
  EXPECT_NE(message([] { WholeBodyInverseDynamics(18, 12, 6, {3, -2}); }).find("task 1 must have >= 1 row, got -2"),
            std::string::npos);
}

}  // namespace
}  // namespace sotvsa::sot::test
