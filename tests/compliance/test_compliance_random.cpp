// The linear theory on random systems against independent references: the vech rows
// (properties (3)-(5)), one level against an explicit-calJ least squares, the hierarchy
// against a lexicographic LS, strict priority (also damped), and the support lifting
// against a KKT statics solve. Each test prints its measured worst error.
#include "compliance_references.hpp"

#include "compliance/math/compliance_solver.hpp"
#include "compliance/math/null_space_hierarchy.hpp"
#include "compliance/math/support_lifting.hpp"
#include "compliance/math/task_vech.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace {

using namespace compliance_test;
using namespace sotvsa::compliance;

TEST(VechRows, NormalMatrixIsTheHadamardSquareAndTheNormIsFrobenius) {
  std::mt19937 rng(11);
  double worst_normal = 0, worst_norm = 0, worst_calJ = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const int m = 1 + trial % 6, na = 3 + trial % 10;
    const MatrixXd J = random_matrix(m, na, rng);
    const VectorXd t = random_uniform(m, 0.2, 2.0, rng);
    MatrixXd w = random_uniform(m * m, 0.0, 2.0, rng).reshaped(m, m);
    w = (w + w.transpose()).eval();
    const TaskVech plain(m), weighted(m, t, w);
    MatrixXd Cv(plain.rows(), na), Cw(weighted.rows(), na);
    plain.build_rows(J, Cv);
    weighted.build_rows(J, Cw);
    const MatrixXd hadamard = (J.transpose() * J).array().square().matrix();
    worst_normal = std::max(worst_normal, (Cv.transpose() * Cv - hadamard).norm() / hadamard.norm());
    // ||Cw Gamma - v||^2 = sum_ab w_ab (t_a t_b (gamma - g*)_ab)^2 (explicit double sum)
    const VectorXd Gamma = random_uniform(na, 0, 1, rng);
    const MatrixXd target = random_psd(m, rng, 1.0);
    VectorXd v(weighted.rows());
    weighted.build_target(target, v);
    const MatrixXd e = J * Gamma.asDiagonal() * J.transpose() - target;
    double sum = 0;
    for (int a = 0; a < m; ++a)
      for (int b = 0; b < m; ++b) sum += w(a, b) * std::pow(t[a] * t[b] * e(a, b), 2);
    worst_norm = std::max(worst_norm, std::abs((Cw * Gamma - v).squaredNorm() - sum) / sum);
    // (4) for any g, even non-symmetric: calJ^T vec(g) = dg(J^T g J)
    const MatrixXd g = random_matrix(m, m, rng);
    const VectorXd lhs = explicit_calJ(J).transpose() * vec(g), rhs = (J.transpose() * g * J).diagonal();
    worst_calJ = std::max(worst_calJ, (lhs - rhs).norm() / rhs.norm());
  }
  // Sums of O(na m^2) products of O(1) terms: a few hundred ulps at most.
  EXPECT_TRUE(worst_below("Cv'Cv vs [[J'J]]", worst_normal, 1e-13));
  EXPECT_TRUE(worst_below("weighted residual vs Frobenius sum", worst_norm, 1e-12));
  EXPECT_TRUE(worst_below("(4) calJ' vec(g) vs dg(J'gJ)", worst_calJ, 1e-12));
}

ComplianceSettings unbounded(double damping = 0) {
  ComplianceSettings s;
  s.bounded = false;
  s.damping = damping;
  return s;
}

// One level on a fixed base (nv = na, no support): (6), the minimum-norm LS solution.
// Both over- (m = 6: 21 equations, na = 12) and under-determined (m = 3: 6 equations).
TEST(SingleLevel, EqualsTheExplicitCalJLeastSquares) {
  std::mt19937 rng(12);
  double worst = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const int m = trial % 2 ? 6 : 3, na = 12;
    const MatrixXd J = random_matrix(m, na, rng);
    const MatrixXd target = random_psd(m, rng, 1.0);
    ComplianceSolver solver(na, na, 0, {TaskVech(m)}, unbounded());
    solver.set_reference(VectorXd::Zero(na));
    const MatrixXd JS(0, na);
    ASSERT_EQ(solver.solve(JS, {&J}, {&target}), ComplianceStatus::ok);
    const VectorXd reference = min_norm_ls(explicit_calJ(J), vec(target));
    worst = std::max(worst, (solver.compliance() - reference).norm() / reference.norm());
  }
  // cond(calJ) of these draws is below ~1e3: the error bound is cond * 1e-16 * small factors.
  EXPECT_TRUE(worst_below("single level vs calJ lstsq (relative)", worst, 1e-10));
}

struct RandomHierarchy {
  int na;
  std::vector<int> sizes;
  std::vector<MatrixXd> J, targets;
  RandomHierarchy(int na_, std::vector<int> sizes_, std::mt19937& rng) : na(na_), sizes(std::move(sizes_)) {
    for (int m : sizes) {
      J.push_back(random_matrix(m, na, rng));
      targets.push_back(random_psd(m, rng, 1.0));
    }
  }
  std::vector<TaskVech> tasks(std::size_t levels) const {
    std::vector<TaskVech> t;
    for (std::size_t k = 0; k < levels; ++k) t.emplace_back(sizes[k]);
    return t;
  }
  std::vector<const MatrixXd*> Js(std::size_t levels) const {
    std::vector<const MatrixXd*> p;
    for (std::size_t k = 0; k < levels; ++k) p.push_back(&J[k]);
    return p;
  }
  std::vector<const MatrixXd*> gammas(std::size_t levels) const {
    std::vector<const MatrixXd*> p;
    for (std::size_t k = 0; k < levels; ++k) p.push_back(&targets[k]);
    return p;
  }
  VectorXd solve(std::size_t levels, double damping, ComplianceSolver** keep = nullptr) const {
    static std::unique_ptr<ComplianceSolver> last;
    last = std::make_unique<ComplianceSolver>(na, na, 0, tasks(levels), unbounded(damping));
    last->set_reference(VectorXd::Zero(na));
    const MatrixXd JS(0, na);
    EXPECT_EQ(last->solve(JS, Js(levels), gammas(levels)), ComplianceStatus::ok);
    if (keep) *keep = last.get();
    return last->compliance();
  }
};

// Levels m = (3, 3, 6) on na = 15: 6 + 6 equations, then 3 degrees of freedom for the
// 21 equations of the last level.
TEST(Hierarchy, EqualsTheLexicographicLeastSquares) {
  std::mt19937 rng(13);
  double worst = 0;
  for (int trial = 0; trial < 60; ++trial) {
    RandomHierarchy h(15, {3, 3, 6}, rng);
    const VectorXd Gamma = h.solve(3, 0);
    std::vector<MatrixXd> A;
    std::vector<VectorXd> b;
    for (int k = 0; k < 3; ++k) {
      A.push_back(explicit_calJ(h.J[static_cast<std::size_t>(k)]));
      b.push_back(vec(h.targets[static_cast<std::size_t>(k)]));
    }
    const VectorXd reference = lexicographic_ls(A, b);
    worst = std::max(worst, (Gamma - reference).norm() / reference.norm());
  }
  // doc: 2e-9 over 11 seeds; here cond(calJ_k Z) < ~1e4
  EXPECT_TRUE(worst_below("hierarchy vs lexicographic calJ LS (relative)", worst, 1e-9));
}

// Level 1's achieved compliance does not move when levels are added below it, with or
// without damping (damping acts on each level's own step only).
TEST(Hierarchy, LowerLevelsNeverChangeHigherOnes) {
  std::mt19937 rng(14);
  double worst = 0;
  for (double damping : {0.0, 1e-2}) {
    for (int trial = 0; trial < 60; ++trial) {
      RandomHierarchy h(12, {3, 2, 6}, rng);
      ComplianceSolver* s = nullptr;
      h.solve(1, damping, &s);
      const MatrixXd alone = s->achieved(0);
      h.solve(3, damping, &s);
      const MatrixXd with_lower = s->achieved(0);
      const MatrixXd level2_with_lower = s->achieved(1);
      h.solve(2, damping, &s);
      worst = std::max(worst, (alone - with_lower).norm() / alone.norm());
      worst = std::max(worst, (s->achieved(1) - level2_with_lower).norm() / level2_with_lower.norm());
    }
  }
  EXPECT_TRUE(worst_below("strict priority leak (relative)", worst, 1e-12));  // doc: 1e-12 with the Cv / 1e-8 recipe
}

// One 6-D foot on a free-floating robot: gamma = J_{|S} D J_{|S}^T equals the statics of
// the springs, the support and the task force, with some rigid joints (Gamma_j = 0).
TEST(SupportLifting, ConstrainedComplianceEqualsKktStatics) {
  std::mt19937 rng(15);
  double worst = 0, worst_base_block = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const int na = 6 + trial % 7, nv = na + 6;
    const MatrixXd JS = random_matrix(6, nv, rng), J = random_matrix(6, nv, rng);
    VectorXd Gamma = random_uniform(na, 0.0, 1.0, rng);
    Gamma[trial % na] = 0;
    SupportLifting lifting(nv, na, 6);
    ASSERT_EQ(lifting.compute(JS), SupportKind::isostatic);
    MatrixXd Jl(6, na);
    lifting.lift(J, Jl);
    const MatrixXd gamma = Jl * Gamma.asDiagonal() * Jl.transpose();
    const MatrixXd statics = kkt_task_compliance(J, JS, Gamma);
    worst = std::max(worst, (gamma - statics).norm() / statics.norm());
    worst_base_block = std::max(worst_base_block, (lift_on_base_block(J, JS, na) - Jl).norm() / Jl.norm());
  }
  // The KKT system's condition number (random J_S, Gamma in [0, 1]) reaches ~1e6: 1e-9
  // leaves an order of magnitude over the measured worst. Doc: 8e-9.
  EXPECT_TRUE(worst_below("J_|S D J_|S' vs KKT statics (relative)", worst, 1e-9));
  EXPECT_TRUE(worst_below("Z form vs J_Sb form (relative)", worst_base_block, 1e-10));
}

// The hierarchy's achieved compliance per level (corrected (8)) is the statics' one.
TEST(SupportLifting, HierarchyOnAFootPredictsTheStatics) {
  std::mt19937 rng(16);
  double worst = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int na = 12, nv = 18;
    const MatrixXd JS = random_matrix(6, nv, rng);
    std::vector<MatrixXd> J = {random_matrix(3, nv, rng), random_matrix(6, nv, rng)};
    std::vector<MatrixXd> targets = {random_psd(3, rng, 0.1), random_psd(6, rng, 0.1)};
    ComplianceSolver solver(nv, na, 6, {TaskVech(3), TaskVech(6)});
    solver.set_bounds(VectorXd::Constant(na, 1e-4), VectorXd::Constant(na, 1.0));
    ASSERT_EQ(solver.solve(JS, {&J[0], &J[1]}, {&targets[0], &targets[1]}), ComplianceStatus::ok);
    for (int k = 0; k < 2; ++k) {
      const MatrixXd statics = kkt_task_compliance(J[static_cast<std::size_t>(k)], JS, solver.compliance());
      worst = std::max(worst, (solver.achieved(k) - statics).norm() / statics.norm());
    }
  }
  EXPECT_TRUE(worst_below("(8) achieved vs KKT statics (relative)", worst, 1e-9));
}

TEST(SupportLifting, UnderConstrainedSupportIsRefused) {
  std::mt19937 rng(17);
  const int na = 8, nv = 14;
  // A point contact (3 rows): the locked robot can still roll about it.
  {
    const MatrixXd JS = random_matrix(3, nv, rng);
    SupportLifting lifting(nv, na, 3);
    EXPECT_EQ(lifting.compute(JS), SupportKind::under_constrained);
    EXPECT_NE(std::string(describe(SupportKind::under_constrained)).find("unbounded"), std::string::npos);
  }
  // Six rows that constrain joints only: nz == na, but the base floats (rank S Z < nz).
  {
    MatrixXd JS = MatrixXd::Zero(6, nv);
    JS.rightCols(na) = random_matrix(6, na, rng);
    SupportLifting lifting(nv, na, 6);
    EXPECT_EQ(lifting.compute(JS), SupportKind::under_constrained);
  }
  // The solver says so and keeps its previous Gamma.
  const MatrixXd J = random_matrix(3, nv, rng), target = random_psd(3, rng, 0.1);
  ComplianceSolver solver(nv, na, 3, {TaskVech(3)});
  const VectorXd before = solver.compliance();
  const MatrixXd point = random_matrix(3, nv, rng);
  EXPECT_EQ(solver.solve(point, {&J}, {&target}), ComplianceStatus::under_constrained_support);
  EXPECT_EQ(solver.compliance(), before);
  EXPECT_NE(std::string(describe(ComplianceStatus::under_constrained_support)).find("rank(S Z) < nz"), std::string::npos);
}

TEST(SupportLifting, NonFiniteInputsHoldTheLastGamma) {
  std::mt19937 rng(18);
  const int na = 6, nv = 12;
  const MatrixXd JS = random_matrix(6, nv, rng);
  MatrixXd J = random_matrix(3, nv, rng);
  const MatrixXd target = random_psd(3, rng, 0.1);
  ComplianceSolver solver(nv, na, 6, {TaskVech(3)});
  ASSERT_EQ(solver.solve(JS, {&J}, {&target}), ComplianceStatus::ok);
  const VectorXd good = solver.compliance();
  J(1, 2) = std::nan("");
  EXPECT_EQ(solver.solve(JS, {&J}, {&target}), ComplianceStatus::not_finite_input);
  EXPECT_EQ(solver.compliance(), good);
}

}  // namespace
