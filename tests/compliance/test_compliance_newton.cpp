// Double support by Newton with the exact Hessian (hyperstatic_newton.hpp): its derivatives
// against finite differences, the same optimum as Levenberg-Marquardt where LM converges,
// the stopping rule on an unreachable reference (HRP-2's balance: a first-order point by
// finite differences, no worse than LM at its end), the warm start over a scenario, and
// the bounds.
#include "compliance_references.hpp"
#include "hyperstatic_cases.hpp"
#include "hrp2_scenarios.hpp"

#include "compliance/math/compliance_solver.hpp"
#include "compliance/math/hyperstatic_newton.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace {

using namespace compliance_test;
using namespace sotvsa::compliance;

// f(Gamma) = 1/2 ||vech_w(C D C^T) - v||^2 from the lifting alone (no code of the solver's).
double cost_of(SupportLifting& lifting, const TaskVech& task, const MatrixXd& J, const VectorXd& v, const VectorXd& Gamma) {
  VectorXd r(task.rows());
  task.build_target(hyperstatic_gamma(lifting, J, Gamma), r);
  return 0.5 * (r - v).squaredNorm();
}

TEST(HyperstaticNewton, GradientAndHessianMatchFiniteDifferences) {
  std::mt19937 rng(61);
  double worst_g = 0, worst_B = 0;
  for_random_double_supports(rng, 20, kNv, kNa, [&](DoubleSupportCase& c, int) {
    const TaskVech task(6, six_d_scaling(0.2), MatrixXd::Ones(6, 6));
    VectorXd v(task.rows());
    task.build_target(random_psd(6, rng, 0.3), v);  // generally unreachable: a large residual
    HyperstaticNewton newton(kNa, {task});
    const VectorXd Gamma = random_uniform(kNa, 0.05, 1.0, rng);
    const std::vector<const MatrixXd*> Js = {&c.J};
    const std::vector<VectorXd> vs = {v};
    newton.derivatives(c.lifting, Js, vs, Gamma);
    const VectorXd g = newton.gradient();
    const MatrixXd B = newton.hessian();
    VectorXd g_fd(kNa);
    MatrixXd B_fd(kNa, kNa);
    for (int j = 0; j < kNa; ++j) {
      const double h = 1e-5 * Gamma[j];
      VectorXd up = Gamma, down = Gamma;
      up[j] += h;
      down[j] -= h;
      g_fd[j] = (cost_of(c.lifting, task, c.J, v, up) - cost_of(c.lifting, task, c.J, v, down)) / (2 * h);
      newton.derivatives(c.lifting, Js, vs, up);
      const VectorXd g_up = newton.gradient();
      newton.derivatives(c.lifting, Js, vs, down);
      B_fd.col(j) = (g_up - newton.gradient()) / (2 * h);
    }
    worst_g = std::max(worst_g, (g - g_fd).norm() / g.norm());
    worst_B = std::max(worst_B, (B - B_fd).norm() / B.norm());
  });
  // O(h^2) truncation ~1e-10, rounding eps f / h
  EXPECT_TRUE(worst_below("Newton: gradient vs central differences of the cost (relative)", worst_g, 1e-7));
  EXPECT_TRUE(worst_below("Newton: exact Hessian vs central differences of the gradient (relative)", worst_B, 1e-6));
}

// Achievable targets, where LM converges (as ComplianceSolver runs it, cold): Newton alone,
// from a start 30 % off (log-normal) as a warm start would be, reaches the same Gamma
// and stops by its rule.
TEST(HyperstaticNewton, SameOptimumAsLevenbergMarquardtWhereItConverges) {
  std::mt19937 rng(62);
  std::normal_distribution<double> noise(0.0, 0.3);
  double worst = 0;
  int compared = 0, most_newton = 0;
  for_random_double_supports(rng, 60, kNv, kNa, [&](DoubleSupportCase& c, int trial) {
    const VectorXd truth = random_uniform(kNa, 0.02, 0.5, rng);
    const MatrixXd target = hyperstatic_gamma(c.lifting, c.J, truth);
    ComplianceSettings s;
    s.hyperstatic = HyperstaticMethod::levenberg_marquardt;
    ComplianceSolver lm(kNv, kNa, 12, {TaskVech(6)}, s);
    lm.set_bounds(VectorXd::Constant(kNa, 1e-3), VectorXd::Constant(kNa, 1.0));
    ASSERT_EQ(lm.solve(c.JS, {&c.J}, {&target}), ComplianceStatus::ok);
    if (!lm.hyperstatic_converged()) return;  // on to the next trial
    ++compared;
    const TaskVech task(6);
    VectorXd v(task.rows());
    task.build_target(target, v);
    HyperstaticNewton newton(kNa, {task});
    VectorXd Gamma = truth;
    for (int j = 0; j < kNa; ++j) Gamma[j] *= std::exp(noise(rng));
    EXPECT_TRUE(newton.solve(c.lifting, {&c.J}, {v}, lm.lower_bound(), lm.upper_bound(), Gamma)) << "trial " << trial;
    most_newton = std::max(most_newton, newton.iterations());
    worst = std::max(worst, (Gamma - lm.compliance()).norm() / lm.compliance().norm());
  });
  std::printf("[measured] %d trials compared; most Newton iterations %d\n", compared, most_newton);
  EXPECT_GT(compared, 50);
  // both at the truth to ~1e-10 (cond(Cv(C)) ~ 1e2)
  EXPECT_TRUE(worst_below("Newton (30 % off start) vs LM where LM converges: Gamma (relative)", worst, 1e-8));
}

// HRP-2 balancing on two feet: the waist's reference (stiff in five directions) is out of
// reach. Newton ends by its stopping rule at a first-order point of the box problem,
// checked by finite differences of the cost (free joints: zero derivative; joints on a
// bound: the derivative pushes outward), with a cost no worse than LM's at its end.
TEST(HyperstaticNewton, UnreachableReferenceEndsAtItsBestResidual) {
  const Hrp2Scenario sc = balance_double_support(200, 0.05);
  ComplianceSettings lm_settings;
  lm_settings.hyperstatic = HyperstaticMethod::levenberg_marquardt;
  const auto lm = sc.make_solver(lm_settings);
  const auto newton = sc.make_solver();
  ASSERT_EQ(sc.solve(*lm, 0), ComplianceStatus::ok);
  ASSERT_EQ(sc.solve(*newton, 0), ComplianceStatus::ok);
  EXPECT_TRUE(newton->hyperstatic_converged());
  EXPECT_LT(newton->hyperstatic_iterations(), 50);
  EXPECT_LE(newton->hyperstatic_cost(), lm->hyperstatic_cost() * (1 + 1e-9));
  std::printf("[measured] HRP-2 balance: cost Newton %.10e (%d iterations), LM %.10e (%d)\n", newton->hyperstatic_cost(),
              newton->hyperstatic_iterations(), lm->hyperstatic_cost(), lm->hyperstatic_iterations());
  // the residual is large: the reference is far from reached
  const MatrixXd& ref = sc.gamma_ref[0];
  EXPECT_GT((newton->achieved(0) - ref).norm(), 0.1 * ref.norm());

  SupportLifting lifting(sc.nv, sc.na, sc.ns);
  ASSERT_EQ(lifting.compute(sc.support[0]), SupportKind::hyperstatic);
  VectorXd v(sc.tasks[0].rows());
  sc.tasks[0].build_target(ref, v);
  const VectorXd Gamma = newton->compliance();
  const VectorXd &lo = newton->lower_bound(), &hi = newton->upper_bound();
  const double f = cost_of(lifting, sc.tasks[0], sc.task[0][0], v, Gamma);
  double worst_free = 0;
  int at_bounds = 0;
  for (int j = 0; j < sc.na; ++j) {
    const double h = 1e-6 * Gamma[j];
    VectorXd up = Gamma, down = Gamma;
    up[j] += h;
    down[j] -= h;
    const double df = (cost_of(lifting, sc.tasks[0], sc.task[0][0], v, up) -
                       cost_of(lifting, sc.tasks[0], sc.task[0][0], v, down)) / (2 * h);
    const double relative = Gamma[j] * df / f;  // d f / d log Gamma_j, relative to f
    if (Gamma[j] <= lo[j]) {
      ++at_bounds;
      EXPECT_GT(relative, -1e-6) << "joint " << j << " on its lower bound would lower the cost inward";
    } else if (Gamma[j] >= hi[j]) {
      ++at_bounds;
      EXPECT_LT(relative, 1e-6) << "joint " << j << " on its upper bound would lower the cost inward";
    } else {
      worst_free = std::max(worst_free, std::abs(relative));
    }
  }
  std::printf("[measured] HRP-2 balance: %d joints on a bound\n", at_bounds);
  EXPECT_TRUE(worst_below("HRP-2 balance: free joints' |d f / d log Gamma_j| / f (central differences)",
                          worst_free, 1e-6));
}

// Over the balance scenario, each solve after the first starts from the previous one and
// ends where a cold solve (a new solver, two starts) ends, within the bounds.
TEST(HyperstaticNewton, WarmStartFromThePreviousSolveMatchesColdSolves) {
  const Hrp2Scenario sc = balance_double_support(200, 1.0);
  const auto warm = sc.make_solver();
  double worst = 0;
  int warm_iterations = 0, cold_iterations = 0;
  for (int i = 0; i < sc.size(); i += 5) {
    ASSERT_EQ(sc.solve(*warm, i), ComplianceStatus::ok);
    EXPECT_EQ(warm->hyperstatic_warm_started(), i > 0) << "solve " << i;
    EXPECT_TRUE(warm->hyperstatic_converged()) << "solve " << i;
    const VectorXd& Gamma = warm->compliance();
    EXPECT_TRUE((Gamma.array() >= warm->lower_bound().array()).all() && (Gamma.array() <= warm->upper_bound().array()).all() &&
                (Gamma.array() > 0).all());
    const auto cold = sc.make_solver();
    ASSERT_EQ(sc.solve(*cold, i), ComplianceStatus::ok);
    EXPECT_FALSE(cold->hyperstatic_warm_started());
    EXPECT_LE(warm->hyperstatic_cost(), cold->hyperstatic_cost() * (1 + 1e-9)) << "solve " << i;
    worst = std::max(worst, (Gamma - cold->compliance()).norm() / cold->compliance().norm());
    if (i > 0) warm_iterations = std::max(warm_iterations, warm->hyperstatic_iterations());
    cold_iterations = std::max(cold_iterations, cold->hyperstatic_iterations());
  }
  std::printf("[measured] most iterations: warm %d, cold %d\n", warm_iterations, cold_iterations);
  EXPECT_TRUE(worst_below("warm vs cold solves over the balance (Gamma, relative)", worst, 1e-8));
}

// Bounds, with a box that allows Gamma = 0 (a joint that can lock): Gamma stays > 0 (K
// finite) and inside the box, on random unreachable targets.
TEST(HyperstaticNewton, RespectsTheBoxAndKeepsComplianceAboveZero) {
  std::mt19937 rng(63);
  for (int trial = 0; trial < 30; ++trial) {
    const MatrixXd JS = random_matrix(12, kNv, rng), J = random_matrix(6, kNv, rng);
    const MatrixXd target = random_psd(6, rng, 0.3);
    ComplianceSolver solver(kNv, kNa, 12, {TaskVech(6)});
    solver.set_bounds(VectorXd::Zero(kNa), VectorXd::Constant(kNa, 0.5));
    ASSERT_EQ(solver.solve(JS, {&J}, {&target}), ComplianceStatus::ok);
    const VectorXd& Gamma = solver.compliance();
    EXPECT_TRUE((Gamma.array() > 0).all()) << "trial " << trial;
    EXPECT_TRUE((Gamma.array() <= 0.5).all()) << "trial " << trial;
    EXPECT_TRUE(solver.hyperstatic_converged()) << "trial " << trial;
  }
}

}  // namespace
