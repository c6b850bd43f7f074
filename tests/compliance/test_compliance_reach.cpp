// Reachable stiffness references (issue 16 item 2): the torque bound K >= |tau| / delta_max
// (closed forms on a fixed base, the springs' deflection at the solution, one and two
// feet, no allocation), its exact form for a nonlinear spring K >= (|tau| - c) / s (closed
// form on a fixed base; against the models' own torque maps: at the bound the spring
// carries |tau| at exactly its limit), and the stiffness each VSA holds inside its MPC's
// barrier margins (closed form for AwAS, central differences of the torque map for MACCEPA).
#include "compliance_references.hpp"

#include "compliance/entity/held_stiffness.hpp"
#include "compliance/math/compliance_solver.hpp"

#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"

#include "allocation_counter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

namespace {

using namespace compliance_test;
using namespace sotvsa::compliance;

// A fixed base, one 1-D task moved by every joint alike, asked softer than K_min gives:
// without torques every joint goes to K_min; a joint carrying tau goes to |tau| / delta_max.
struct SoftAxis {
  static constexpr int na = 3;
  MatrixXd J = MatrixXd::Ones(1, na);
  MatrixXd asked = MatrixXd::Constant(1, 1, 1.0);  // above 3 / K_min = 0.3
  ComplianceSolver solver{na, na, 0, {TaskVech(1)}};
  SoftAxis() {
    solver.set_stiffness_range(VectorXd::Constant(na, 10.0), VectorXd::Constant(na, 1000.0));
    solver.set_deflection_limit(VectorXd::Constant(na, 0.1));
  }
};

TEST(ComplianceReach, ATorqueRaisesTheStiffnessToCarryItWithinTheDeflectionLimit) {
  SoftAxis s;
  VectorXd tau(3);
  tau << 5.0, -50.0, 0.0;  // N m: K >= 50 and >= 500, joint 2 free to go to K_min
  ASSERT_EQ(s.solver.solve(MatrixXd(0, 3), {&s.J}, {&s.asked}, &tau), ComplianceStatus::ok);
  const VectorXd K = s.solver.compliance().cwiseInverse();
  EXPECT_NEAR(K[0], 50.0, 1e-9);
  EXPECT_NEAR(K[1], 500.0, 1e-9);
  EXPECT_NEAR(K[2], 10.0, 1e-9);
  double worst = 0;
  for (int j = 0; j < 3; ++j) {  // the spring's deflection tau / K within 0.1 rad
    EXPECT_LE(std::abs(tau[j]) / K[j], 0.1 * (1 + 1e-12)) << "joint " << j;
    worst = std::max(worst, std::abs(tau[j]) / K[j]);
  }
  std::printf("[measured] largest deflection tau/K: %.6g rad (limit 0.1)\n", worst);
  EXPECT_EQ(s.solver.torque_bounded_joints(), 2);
  // the achieved compliance, the closed form J K^-1 J^T
  EXPECT_NEAR(s.solver.achieved(0)(0, 0), 1 / 50.0 + 1 / 500.0 + 1 / 10.0, 1e-15);
  // the miss names the joints held stiff by their torque
  const ComplianceMisses& m = s.solver.misses();
  EXPECT_EQ(m.verdict(0, 0), AxisVerdict::too_stiff);
  for (int j = 0; j < 3; ++j) EXPECT_TRUE(m.limits(0, 0, j)) << "joint " << j << " is at its soft bound";
  // without the torques: every joint at K_min
  ASSERT_EQ(s.solver.solve(MatrixXd(0, 3), {&s.J}, {&s.asked}), ComplianceStatus::ok);
  EXPECT_LT((s.solver.compliance() - VectorXd::Constant(3, 0.1)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(s.solver.torque_bounded_joints(), 0);
}

TEST(ComplianceReach, ATorqueBeyondWhatKmaxCarriesLeavesTheJointAtKmax) {
  SoftAxis s;
  const VectorXd tau = Eigen::Vector3d(500.0, 0.0, 0.0);  // needs K = 5000 > K_max = 1000
  ASSERT_EQ(s.solver.solve(MatrixXd(0, 3), {&s.J}, {&s.asked}, &tau), ComplianceStatus::ok);
  EXPECT_NEAR(1 / s.solver.compliance()[0], 1000.0, 1e-9);
  EXPECT_TRUE(s.solver.torque_beyond_stiffest(0));
  EXPECT_FALSE(s.solver.torque_beyond_stiffest(1));
}

// The exact bound on a fixed base: joint j's spring carries c_j + s_j K at its limit, so
// K_j = (|tau_j| - c_j) / s_j; a torque within c_j bounds nothing (K_min).
TEST(ComplianceReach, TheExactBoundIsTheTorqueAtTheLimitOverItsSlope) {
  SoftAxis s;
  s.solver.set_torque_at_deflection_limit(Eigen::Vector3d(2.0, 10.0, 3.0), Eigen::Vector3d(0.05, 0.1, 0.1));
  const VectorXd tau = Eigen::Vector3d(5.0, -50.0, 2.5);  // (5 - 2) / 0.05 = 60, (50 - 10) / 0.1 = 400; 2.5 < 3
  ASSERT_EQ(s.solver.solve(MatrixXd(0, 3), {&s.J}, {&s.asked}, &tau), ComplianceStatus::ok);
  const VectorXd K = s.solver.compliance().cwiseInverse();
  EXPECT_NEAR(K[0], 60.0, 1e-9);
  EXPECT_NEAR(K[1], 400.0, 1e-9);
  EXPECT_NEAR(K[2], 10.0, 1e-9);
  EXPECT_EQ(s.solver.torque_bounded_joints(), 2);
  // the linear spring is the offset-0 case: set_deflection_limit(0.1) is 0 + 0.1 K
  s.solver.set_deflection_limit(VectorXd::Constant(3, 0.1));
  EXPECT_EQ(s.solver.torque_at_limit_offset(), VectorXd::Zero(3));
  EXPECT_EQ(s.solver.torque_at_limit_slope(), VectorXd::Constant(3, 0.1));
  EXPECT_THROW(s.solver.set_torque_at_deflection_limit(VectorXd::Zero(3), Eigen::Vector3d(0.1, 0.0, 0.1)),
               std::invalid_argument);
}

// x2 where the model's stiffness at zero deflection is K0, by bisection on its own map
// (monotonic in x2 on both models), independent of the fit under test.
double x2_of_stiffness(const sotvsa::vsa::ActuatorModel& m, double K0) {
  double lo = m.limits().x2_min, hi = m.limits().x2_max;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (m.stiffness(0.0, mid) < K0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Against the models' own torque maps: at K0 = (|tau| - c) / s, random |tau| that the
// stiffness range can carry, the spring carries |tau| at exactly the deflection limit, on
// AwAS and MACCEPA; c and s are the closed forms of docs/compliance.md sec. 12 (AwAS 0 and
// sin(2 d) / 2; MACCEPA k B C sin d (1 - (C - B) / L(d)) and (C - B) sin d / L(d)). The
// linear bound |tau| / d against the same maps: AwAS always too soft; MACCEPA too stiff
// below K0 = c / (d - s) and too soft above it.
TEST(ComplianceReach, TheExactBoundCarriesTheTorqueAtExactlyTheDeflectionLimit) {
  const sotvsa::vsa::AwasModel awas;
  const sotvsa::vsa::MaccepaModel maccepa;
  std::mt19937 rng(173);
  for (const sotvsa::vsa::ActuatorModel* m : std::initializer_list<const sotvsa::vsa::ActuatorModel*>{&awas, &maccepa}) {
    const double d = held_stiffness(*m).deflection_max;
    const TorqueAtDeflection c = torque_at_deflection(*m, d);
    const bool is_awas = m == &awas;
    if (is_awas) {
      EXPECT_NEAR(c.offset, 0.0, 1e-9);
      EXPECT_NEAR(c.slope, std::sin(2 * d) / 2, 1e-12);
    } else {
      const double k = m->parameter("k"), B = m->parameter("B"), C = m->parameter("C");
      const double L = std::sqrt(B * B + C * C - 2 * B * C * std::cos(d));
      EXPECT_NEAR(c.offset, k * B * C * std::sin(d) * (1 - (C - B) / L), 1e-9);
      EXPECT_NEAR(c.slope, (C - B) * std::sin(d) / L, 1e-12);
    }
    const double K_lo = m->stiffness(0.0, m->limits().x2_min), K_hi = m->stiffness(0.0, m->limits().x2_max);
    std::uniform_real_distribution<double> carried(c.offset + c.slope * (K_lo + 1e-3 * (K_hi - K_lo)),
                                                   c.offset + c.slope * K_hi);
    double worst = 0, linear_short = 0, linear_over = 0;
    for (int i = 0; i < 200; ++i) {
      const double tau = carried(rng) * (i % 2 ? -1 : 1);
      const double K0 = (std::abs(tau) - c.offset) / c.slope;
      const double at_limit = m->torque(d, x2_of_stiffness(*m, K0));
      worst = std::max(worst, std::abs(at_limit - std::abs(tau)) / std::abs(tau));
      const double K_linear = std::abs(tau) / d;
      if (K_linear > K_hi) continue;
      const double linear_at_limit = m->torque(d, x2_of_stiffness(*m, K_linear));  // carried by the linear bound's spring
      if (linear_at_limit < std::abs(tau)) linear_short = std::max(linear_short, K_linear);
      else linear_over = std::max(linear_over, K_linear);
    }
    EXPECT_LT(worst, 1e-9) << m->name();
    if (is_awas) {
      EXPECT_EQ(linear_over, 0.0) << "the linear bound is too soft at every AwAS stiffness";
      EXPECT_GT(linear_short, 0.0);
    } else {  // the crossing K0 = c / (d - s): below it the linear bound is stiffer than needed
      const double K_cross = c.offset / (d - c.slope);
      EXPECT_LE(linear_over, K_cross * (1 + 1e-9));
      EXPECT_GT(linear_short, K_cross);
      std::printf("[measured] MACCEPA: the linear bound |tau| / %.2f is too stiff below K0 = %.1f N m/rad "
                  "(|tau| = %.1f N m) and too soft above it\n", d, K_cross, K_cross * d);
    }
    std::printf("[measured] %s at d = %.3f rad: torque at the limit %.4f + %.6f K0; at the exact bound the spring "
                "carries |tau| there to %.1e (200 random torques)\n", std::string(m->name()).c_str(), d, c.offset,
                c.slope, worst);
  }
}

TEST(ComplianceReach, TwoFeetKeepTheTorqueBoundToo) {
  std::mt19937 rng(171);
  constexpr int na = 12, nv = 18;
  for (int trial = 0; trial < 10; ++trial) {
    const MatrixXd JS = random_matrix(12, nv, rng), J = random_matrix(6, nv, rng);
    const MatrixXd asked = random_psd(6, rng, 0.5);  // soft: pushes joints toward K_min
    const VectorXd tau = random_matrix(na, 1, rng, 30.0);
    ComplianceSolver solver(nv, na, 12, {TaskVech(6)});
    solver.set_stiffness_range(VectorXd::Constant(na, 1.0), VectorXd::Constant(na, 1e4));
    solver.set_deflection_limit(VectorXd::Constant(na, 0.2));
    const ComplianceStatus st = solver.solve(JS, {&J}, {&asked}, &tau);
    ASSERT_TRUE(st == ComplianceStatus::ok || st == ComplianceStatus::not_optimal) << describe(st);
    ASSERT_EQ(solver.support_kind(), SupportKind::hyperstatic);
    EXPECT_GT(solver.torque_bounded_joints(), 0);
    for (int j = 0; j < na; ++j)
      EXPECT_LE(std::abs(tau[j]) * solver.compliance()[j], 0.2 * (1 + 1e-9)) << "trial " << trial << ", joint " << j;
  }
}

TEST(ComplianceReach, ATorqueBoundedSolveAllocatesNothing) {
  std::mt19937 rng(172);
  constexpr int na = 30, nv = 36;
  for (int ns : {6, 12}) {
    MatrixXd JS = random_matrix(ns, nv, rng), J = random_matrix(6, nv, rng);
    const MatrixXd asked = random_psd(6, rng, 0.5);
    VectorXd tau = random_matrix(na, 1, rng, 30.0);
    ComplianceSolver solver(nv, na, ns, {TaskVech(6)});
    solver.set_stiffness_range(VectorXd::Constant(na, 1.0), VectorXd::Constant(na, 1e4));
    solver.set_deflection_limit(VectorXd::Constant(na, 0.2));
    const std::vector<const MatrixXd*> Js{&J}, gammas{&asked};
    ASSERT_NE(solver.solve(JS, Js, gammas, &tau), ComplianceStatus::solver_failed);
    JS += random_matrix(ns, nv, rng, 1e-2);
    tau += random_matrix(na, 1, rng, 1.0);
    EXPECT_EQ(sotvsa::test::allocations_during([&] { solver.solve(JS, Js, gammas, &tau); }), 0) << "ns = " << ns;
  }
}

TEST(ComplianceReach, AwasHoldsTwoKrSquaredInsideItsBarrier) {
  const sotvsa::vsa::AwasModel awas;
  const double k = awas.parameter("k"), r_min = awas.limits().x2_min, r_max = awas.limits().x2_max;
  const double eps = 0.05 * (r_max - r_min);  // the MPC's default margin, 5 % of the range
  const HeldStiffness h = held_stiffness(awas);
  // K = d tau / d phi = 2 k r^2 cos(2 phi), at phi = 0 (awas_model.hpp)
  EXPECT_NEAR(h.K_min, 2 * k * (r_min + eps) * (r_min + eps), 1e-9 * h.K_max);
  EXPECT_NEAR(h.K_max, 2 * k * (r_max - eps) * (r_max - eps), 1e-9 * h.K_max);
  const double x1_eps = 0.05 * (awas.limits().x1_max - awas.limits().x1_min);
  EXPECT_NEAR(h.deflection_max, awas.limits().x1_max - x1_eps, 1e-15);
  std::printf("[measured] AwAS held inside the barrier: K in [%.1f, %.1f] N m/rad (mechanical [%.0f, %.0f]), "
              "deflection %.3f rad\n", h.K_min, h.K_max, awas.stiffness(0, r_min), awas.stiffness(0, r_max), h.deflection_max);
  // a wider margin holds less
  const HeldStiffness wide = held_stiffness(awas, 0.2);
  EXPECT_LT(wide.K_max, h.K_max);
  EXPECT_GT(wide.K_min, h.K_min);
}

TEST(ComplianceReach, MaccepaHeldRangeMatchesDifferencesOfItsTorque) {
  const sotvsa::vsa::MaccepaModel maccepa;
  const auto& l = maccepa.limits();
  const double eps = 0.05 * (l.x2_max - l.x2_min), h1 = 1e-6;
  const HeldStiffness h = held_stiffness(maccepa);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int i = 0; i <= 32; ++i) {  // K(0, x2) = d tau / d x1 by central differences
    const double x2 = l.x2_min + eps + (l.x2_max - l.x2_min - 2 * eps) * i / 32;
    const double K = (maccepa.torque(h1, x2) - maccepa.torque(-h1, x2)) / (2 * h1);
    lo = std::min(lo, K);
    hi = std::max(hi, K);
  }
  EXPECT_NEAR(h.K_min, lo, 1e-6 * hi);
  EXPECT_NEAR(h.K_max, hi, 1e-6 * hi);
  std::printf("[measured] MACCEPA held inside the barrier: K in [%.2f, %.1f] N m/rad (mechanical [%.0f, %.0f]), "
              "deflection %.3f rad\n", h.K_min, h.K_max, maccepa.stiffness(0, l.x2_min), maccepa.stiffness(0, l.x2_max),
              h.deflection_max);
  EXPECT_LT(h.K_max, maccepa.stiffness(0, l.x2_max));
}

}  // namespace
