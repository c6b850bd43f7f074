// Bounded compliance: the box QP against exhaustive 3^n enumeration of its faces (with
// and without equalities), and the bounded cascade keeping the higher levels' optimum.
#include "compliance_references.hpp"

#include "compliance/math/bounded_cascade.hpp"
#include "compliance/math/box_qp.hpp"
#include "compliance/math/compliance_solver.hpp"
#include "compliance/math/null_space_hierarchy.hpp"
#include "compliance/math/task_vech.hpp"

#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <cstdio>

namespace {

using namespace compliance_test;
using namespace sotvsa::compliance;

double objective(const MatrixXd& H, const VectorXd& g, const VectorXd& x) { return 0.5 * x.dot(H * x) - g.dot(x); }

// Compliance-like QPs: H = Cv'Cv + eps I (rank-deficient Cv), g from a random target, so
// that many bounds are active.
struct RandomQp {
  MatrixXd H;
  VectorXd g, lo, hi;
  RandomQp(int n, std::mt19937& rng) {
    const MatrixXd Cv = random_matrix(std::max(1, n - 1), n, rng);
    H = Cv.transpose() * Cv;
    H.diagonal().array() += 1e-6 * H.norm();
    g = Cv.transpose() * random_matrix(Cv.rows(), 1, rng);
    lo = random_uniform(n, -1.0, 0.0, rng);
    hi = lo + random_uniform(n, 0.1, 1.0, rng);
  }
};

TEST(BoxQp, MatchesExhaustiveEnumeration) {
  std::mt19937 rng(21);
  double worst = 0;
  int active_seen = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 2 + trial % 5;
    RandomQp p(n, rng);
    const MatrixXd none(n, 0);
    double best = 0;
    const VectorXd ref = enumerate_box_qp(p.H, p.g, p.lo, p.hi, none, 0.5 * (p.lo + p.hi), &best);
    BoxQp qp(n);
    VectorXd x = 0.5 * (p.lo + p.hi);
    ASSERT_EQ(qp.solve(p.H, p.g, p.lo, p.hi, none, x), QpStatus::optimal);
    for (int a : qp.active()) active_seen += a != 0;
    const double scale = std::abs(best) + p.g.norm() * (p.hi - p.lo).norm();
    worst = std::max(worst, std::abs(objective(p.H, p.g, x) - best) / scale);
    EXPECT_LT((x - ref).cwiseAbs().maxCoeff(), 1e-6 * (p.hi - p.lo).maxCoeff()) << "trial " << trial;
  }
  EXPECT_GT(active_seen, 100) << "the draws must exercise the bounds";
  // the same face is found; what is left is the LLT's rounding
  EXPECT_TRUE(worst_below("box QP vs enumeration, objective (relative)", worst, 1e-12));
}

TEST(BoxQp, WithEqualitiesMatchesExhaustiveEnumeration) {
  std::mt19937 rng(22);
  double worst = 0, worst_equality = 0;
  for (int trial = 0; trial < 150; ++trial) {
    const int n = 3 + trial % 4, ne = 1 + trial % (n - 1);
    RandomQp p(n, rng);
    const MatrixXd E = Eigen::HouseholderQR<MatrixXd>(random_matrix(n, ne, rng)).householderQ() * MatrixXd::Identity(n, ne);
    const VectorXd x0 = p.lo + (p.hi - p.lo).cwiseProduct(random_uniform(n, 0.2, 0.8, rng));
    double best = 0;
    enumerate_box_qp(p.H, p.g, p.lo, p.hi, E, x0, &best);
    BoxQp qp(n);
    VectorXd x = x0;
    ASSERT_EQ(qp.solve(p.H, p.g, p.lo, p.hi, E, x), QpStatus::optimal);
    ASSERT_TRUE(((x - p.lo).array() >= -1e-15).all() && ((p.hi - x).array() >= -1e-15).all());
    const double scale = std::abs(best) + p.g.norm() * (p.hi - p.lo).norm();
    worst = std::max(worst, std::abs(objective(p.H, p.g, x) - best) / scale);
    worst_equality = std::max(worst_equality, (E.transpose() * (x - x0)).norm());
  }
  EXPECT_TRUE(worst_below("box QP with equalities vs enumeration, objective (relative)", worst, 1e-12));
  EXPECT_TRUE(worst_below("equality drift", worst_equality, 1e-14));
}

struct Levels {
  int na;
  std::vector<TaskVech> tasks;
  std::vector<MatrixXd> Cv;
  std::vector<VectorXd> v;
  Levels(int na_, const std::vector<int>& sizes, std::mt19937& rng) : na(na_) {
    for (int m : sizes) {
      tasks.emplace_back(m);
      const MatrixXd J = random_matrix(m, na, rng);
      Cv.emplace_back(tasks.back().rows(), na);
      v.emplace_back(tasks.back().rows());
      tasks.back().build_rows(J, Cv.back());
      tasks.back().build_target(random_psd(m, rng, 0.3), v.back());
    }
  }
  std::vector<int> rows(std::size_t n) const {
    std::vector<int> r;
    for (std::size_t k = 0; k < n; ++k) r.push_back(tasks[k].rows());
    return r;
  }
  VectorXd cascade(std::size_t n, const VectorXd& lo, const VectorXd& hi, const VectorXd& ref) const {
    std::vector<MatrixXd> C(Cv.begin(), Cv.begin() + static_cast<long>(n));
    std::vector<VectorXd> t(v.begin(), v.begin() + static_cast<long>(n));
    NullSpaceHierarchy h(na, rows(n));
    h.analyse(C);
    BoundedCascade cascade(na);
    VectorXd Gamma(na);
    EXPECT_EQ(cascade.solve(h, C, t, lo, hi, ref, Gamma), QpStatus::optimal);
    return Gamma;
  }
};

// Each level's optimal Cv_i Gamma survives the levels below it.
TEST(BoundedCascade, PreservesTheHigherLevels) {
  std::mt19937 rng(23);
  double worst = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Levels l(8, {2, 2, 3}, rng);
    const VectorXd lo = VectorXd::Constant(8, 0.01), hi = VectorXd::Constant(8, 1.0), ref = VectorXd::Constant(8, 0.3);
    const VectorXd G1 = l.cascade(1, lo, hi, ref), G2 = l.cascade(2, lo, hi, ref), G3 = l.cascade(3, lo, hi, ref);
    worst = std::max(worst, (l.Cv[0] * (G3 - G1)).norm() / (l.Cv[0] * G1).norm());
    worst = std::max(worst, (l.Cv[1] * (G3 - G2)).norm() / (l.Cv[1] * G2).norm());
    worst = std::max(worst, (l.Cv[0] * (G2 - G1)).norm() / (l.Cv[0] * G1).norm());
  }
  EXPECT_TRUE(worst_below("bounded cascade: change of the higher levels (relative)", worst, 1e-13));  // doc: 2e-14
}

// Level 2 of the cascade is the optimum of its exact (unregularised) problem: min
// ||Cv_2 Gamma - v_2|| over the box and level 1's optimal set, by enumeration.
TEST(BoundedCascade, EachLevelIsOptimalUnderTheHigherOnes) {
  std::mt19937 rng(24);
  double worst = 0, worst_level1 = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int na = 6;
    Levels l(na, {1, 3}, rng);  // level 1: 1 equation; level 2: 6 equations on 5 freedoms
    const VectorXd lo = VectorXd::Constant(na, 0.01), hi = VectorXd::Constant(na, 1.0), ref = VectorXd::Constant(na, 0.3);
    const VectorXd G1 = l.cascade(1, lo, hi, ref), G2 = l.cascade(2, lo, hi, ref);
    // level 1 alone against enumeration of its exact problem
    double best1 = 0;
    const MatrixXd none(na, 0);
    const MatrixXd H1 = l.Cv[0].transpose() * l.Cv[0];
    enumerate_box_qp(H1, l.Cv[0].transpose() * l.v[0], lo, hi, none, G1, &best1);
    const double f1 = 0.5 * (l.Cv[0] * G1 - l.v[0]).squaredNorm(), e1 = best1 + 0.5 * l.v[0].squaredNorm();
    // relative to the objective's scale: the target's and the optimum's (either may be ~0)
    worst_level1 = std::max(worst_level1, std::abs(f1 - e1) / (0.5 * l.v[0].squaredNorm() + e1));
    // level 2 with level 1's row space fixed at G1; that row space from an SVD of Cv_1
    // here, independently of the library's hierarchy
    const Eigen::JacobiSVD<MatrixXd> svd(l.Cv[0], Eigen::ComputeFullV);
    int rank = 0;
    while (rank < svd.singularValues().size() &&
           svd.singularValues()[rank] > 1e-10 * svd.singularValues()[0]) {
      ++rank;
    }
    const MatrixXd E = svd.matrixV().leftCols(rank);
    const MatrixXd H2 = l.Cv[1].transpose() * l.Cv[1];
    double best2 = 0;
    enumerate_box_qp(H2, l.Cv[1].transpose() * l.v[1], lo, hi, E, G1, &best2);
    const double f2 = 0.5 * (l.Cv[1] * G2 - l.v[1]).squaredNorm(), e2 = best2 + 0.5 * l.v[1].squaredNorm();
    worst = std::max(worst, std::abs(f2 - e2) / (0.5 * l.v[1].squaredNorm() + e2));
  }
  // The proximal passes leave (eps/(sigma^2+eps))^3 of the regularisation bias (below
  // 1e-12 for sigma^2 > 1e-4 ||Cv||^2) and the LLT's rounding: 1e-11 (doc: 3e-9).
  EXPECT_TRUE(worst_below("cascade level 1 vs enumeration, objective (relative)", worst_level1, 1e-11));
  EXPECT_TRUE(worst_below("cascade level 2 vs enumeration, objective (relative)", worst, 1e-11));
}

// Without bounds active, the cascade is the unbounded hierarchy (with the reference as
// the start of the free directions).
TEST(BoundedCascade, EqualsTheHierarchyWhenNoBoundIsActive) {
  std::mt19937 rng(25);
  double worst = 0;
  int compared = 0;
  for (int trial = 0; trial < 100 && compared < 20; ++trial) {
    const int na = 10;
    Levels l(na, {2, 2}, rng);  // 3 + 3 equations: 4 free directions left to the reference
    const VectorXd ref = VectorXd::Constant(na, 0.5);
    NullSpaceHierarchy h(na, l.rows(2));
    h.analyse(l.Cv);
    VectorXd free(na);
    h.solve(l.Cv, l.v, ref, 0.0, free);
    if (free.minCoeff() < -1.5 || free.maxCoeff() > 2.5) continue;  // a bound would be active
    ++compared;
    const VectorXd bounded = l.cascade(2, VectorXd::Constant(na, -2.0), VectorXd::Constant(na, 3.0), ref);
    worst = std::max(worst, (bounded - free).norm() / free.norm());
  }
  ASSERT_GE(compared, 10);
  // cond(H_k) <= 1/regularization = 1e8, refined by the proximal passes
  EXPECT_TRUE(worst_below("cascade vs unbounded hierarchy, no active bound (relative)", worst, 1e-11));
}

}  // namespace
