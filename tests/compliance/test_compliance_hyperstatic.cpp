// Double (hyperstatic) support: the nonlinear compliance C D C^T against KKT statics, its
// derivative c_j c_j^T by finite differences, and Levenberg-Marquardt recovering an
// achievable target from the one-foot start.
#include "compliance_references.hpp"
#include "hyperstatic_cases.hpp"

#include "compliance/math/compliance_solver.hpp"
#include "compliance/math/support_lifting.hpp"
#include "compliance/math/task_vech.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace {

using namespace compliance_test;
using namespace sotvsa::compliance;

TEST(Hyperstatic, TwoFeetAreHyperstatic) {
  std::mt19937 rng(31);
  SupportLifting lifting(kNv, kNa, 12);
  EXPECT_EQ(lifting.compute(random_matrix(12, kNv, rng)), SupportKind::hyperstatic);
  EXPECT_EQ(lifting.nz(), kNa - 6);
}

TEST(Hyperstatic, ComplianceEqualsKktStatics) {
  std::mt19937 rng(32);
  double worst = 0;
  for_random_double_supports(rng, 100, kNv, kNa, [&](DoubleSupportCase& c, int) {
    const VectorXd Gamma = random_uniform(kNa, 0.01, 1.0, rng);
    const MatrixXd gamma = hyperstatic_gamma(c.lifting, c.J, Gamma);
    const MatrixXd statics = kkt_task_compliance(c.J, c.JS, Gamma);
    worst = std::max(worst, (gamma - statics).norm() / statics.norm());
  });
  // doc: 1.2e-14; the KKT solve's conditioning (Gamma spread 100x) dominates
  EXPECT_TRUE(worst_below("hyperstatic C D C' vs KKT statics (relative)", worst, 1e-11));
}

// A fixed lifting (J Z H^+) is not the hyperstatic compliance: the springs share the
// internal load, so the answer depends on Gamma non-linearly.
TEST(Hyperstatic, NoFixedLiftingIsRight) {
  std::mt19937 rng(33);
  double best = 1e300;
  for_random_double_supports(rng, 50, kNv, kNa, [&](DoubleSupportCase& c, int) {
    const VectorXd Gamma = random_uniform(kNa, 0.01, 1.0, rng);
    const MatrixXd fixed = c.J * c.lifting.Z() * c.lifting.H().completeOrthogonalDecomposition().pseudoInverse();
    const MatrixXd statics = kkt_task_compliance(c.J, c.JS, Gamma);
    best = std::min(best, (fixed * Gamma.asDiagonal() * fixed.transpose() - statics).norm() / statics.norm());
  });
  report("smallest error of J Z H^+ (relative)", best);
  EXPECT_GT(best, 1e-3);  // doc: >= 6e-3
}

// gamma is homogeneous of degree 1 and d gamma / d Gamma_j = c_j c_j^T.
TEST(Hyperstatic, DerivativeIsTheRankOneTermOfEachJoint) {
  std::mt19937 rng(34);
  double worst = 0, worst_homogeneity = 0;
  for_random_double_supports(rng, 30, kNv, kNa, [&](DoubleSupportCase& c, int) {
    const VectorXd Gamma = random_uniform(kNa, 0.05, 1.0, rng);
    c.lifting.set_hyperstatic_compliance(Gamma);
    MatrixXd C(6, kNa);
    c.lifting.lift(c.J, C);
    const MatrixXd gamma = C * Gamma.asDiagonal() * C.transpose();
    worst_homogeneity = std::max(worst_homogeneity, (hyperstatic_gamma(c.lifting, c.J, 2 * Gamma) - 2 * gamma).norm() / gamma.norm());
    for (int j = 0; j < kNa; ++j) {
      const double h = 1e-5 * Gamma[j];
      VectorXd up = Gamma, down = Gamma;
      up[j] += h;
      down[j] -= h;
      const MatrixXd fd = (hyperstatic_gamma(c.lifting, c.J, up) - hyperstatic_gamma(c.lifting, c.J, down)) / (2 * h);
      const MatrixXd cc = C.col(j) * C.col(j).transpose();
      worst = std::max(worst, (fd - cc).norm() / std::max(cc.norm(), 1e-12 * gamma.norm()));
    }
  });
  // central differences: O(h^2) truncation with h = 1e-5 Gamma_j (~1e-10) plus rounding
  // eps |gamma| / h (~1e-11 relative to gamma); doc: 2e-7.
  EXPECT_TRUE(worst_below("d gamma/d Gamma_j vs c_j c_j' (central differences, relative)", worst, 1e-7));
  EXPECT_TRUE(worst_below("homogeneity of degree 1 (relative)", worst_homogeneity, 1e-12));
}

// A target that some Gamma in the box achieves exactly (6-D task: 21 equations for 12
// joints) is recovered: LM from the one-foot start and from the reference, the better
// kept (from the one-foot start alone, 1 trial in 40 ended in a local minimum on a bound).
TEST(Hyperstatic, LevenbergMarquardtRecoversAnAchievableTarget) {
  std::mt19937 rng(35);
  double worst_gamma = 0, worst_target = 0;
  int worst_iterations = 0;
  for_random_double_supports(rng, 100, kNv, kNa, [&](DoubleSupportCase& c, int trial) {
    const VectorXd truth = random_uniform(kNa, 0.02, 0.5, rng);
    const MatrixXd target = hyperstatic_gamma(c.lifting, c.J, truth);
    ComplianceSolver solver(kNv, kNa, 12, {TaskVech(6)});
    solver.set_bounds(VectorXd::Constant(kNa, 1e-3), VectorXd::Constant(kNa, 1.0));
    ASSERT_EQ(solver.solve(c.JS, {&c.J}, {&target}), ComplianceStatus::ok);
    EXPECT_TRUE(solver.hyperstatic_converged()) << "trial " << trial;
    worst_iterations = std::max(worst_iterations, solver.hyperstatic_iterations());
    worst_gamma = std::max(worst_gamma, (solver.compliance() - truth).norm() / truth.norm());
    worst_target = std::max(worst_target, (solver.achieved(0) - target).norm() / target.norm());
    // and the achieved compliance is the statics' one
    const MatrixXd statics = kkt_task_compliance(c.J, c.JS, solver.compliance());
    EXPECT_LT((solver.achieved(0) - statics).norm() / statics.norm(), 1e-11);
  });
  std::printf("[measured] LM: most iterations %d\n", worst_iterations);
  // doc: 7e-15 on achievable targets
  EXPECT_TRUE(worst_below("LM: achieved vs target (relative)", worst_target, 1e-10));
  // Gamma from gamma: amplified by cond(Cv(C)) ~ 1e2
  EXPECT_TRUE(worst_below("LM: recovered Gamma (relative)", worst_gamma, 1e-8));
}

}  // namespace
