// ContactDynamics against the dense textbook quantities (docs/wholebody.md sec. 1, 2, 5),
// on random systems (na = 12, nv = 18) for the three support models, 11 seeds x 10 systems.
// Tolerances: the quantities are O(1) to O(1e2) here (A has eigenvalues >= 0.2); 1e-9
// relative allows for the condition of J A^-1 J' (up to ~1e4) times rounding, and is
// still seven orders below the smallest error a wrong formula gives (>= 1e-2).
#include "sot/math/contact_dynamics.hpp"

#include "measured.hpp"
#include "message_of.hpp"
#include "random_systems.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace sotvsa::sot::test {
namespace {

using ::sotvsa::test::message_of;
using ::sotvsa::test::report;
using ::sotvsa::test::worst_below;


template <class F>
void for_each_system(F&& f) {
  for_each_random(1000, [](Support s, std::mt19937& rng) { return random_system(s, rng); }, f);
}

double rel(const MatrixXd& a, const MatrixXd& b) { return (a - b).norm() / (1.0 + b.norm()); }

TEST(ContactDynamics, ProjectorIdentitiesHoldWithThePseudoInverse) {
  double worst = 0;
  for_each_system([&](Support, const System& s, std::mt19937&) {
    const Dense d(s);
    worst = std::max({worst, rel(d.N * d.N, d.N), (s.Js * d.N).norm() / (1 + s.Js.norm()),
                      rel(d.Ainv * d.N.transpose(), d.N * d.Ainv)});
  });
  EXPECT_TRUE(worst_below("projector identities", worst, 1e-10));
}

TEST(ContactDynamics, ClosedFormsEqualTheDenseDefinitions) {
  double worst = 0;
  for_each_system([&](Support sup, const System& s, std::mt19937&) {
    const Dense d(s);
    ContactDynamics cd(s.nv, s.na, static_cast<int>(s.Js.rows()));
    ASSERT_TRUE(cd.compute(s.A, s.b, s.Js, s.as));
    EXPECT_EQ(cd.contact_rank(), sup == Support::two_feet ? 12 : 6);
    worst = std::max({worst, rel(cd.B(), d.B), rel(cd.qdd0(), d.qdd0), rel(cd.Phi(), d.Phi), rel(cd.f0(), d.f0),
                      rel(cd.Lambda(), d.Lambda)});
    // torques cannot accelerate a rigid support
    worst = std::max(worst, (s.Js * cd.B()).norm() / (1 + s.Js.norm() * cd.B().norm()));
  });
  EXPECT_TRUE(worst_below("closed forms vs dense (relative)", worst, 1e-9));
}

// A qdd + b_S = (S N_S)^T tau with N_S = I - A^-1 J' Lambda J and b_S = N_S' b + J' Lambda a,
// for the constrained qdd; the paper's printed N_c (= N_S') does not satisfy it.
TEST(ContactDynamics, CorrectedEquationTwoHoldsAndThePrintedOneDoesNot) {
  double worst = 0, best_printed = 1e300;
  for_each_system([&](Support, const System& s, std::mt19937& rng) {
    const Dense d(s);
    const VectorXd tau = random_vector(s.na, rng, 10.0);
    const Kkt fd = kkt_forward_dynamics(s.A, s.b, s.Js, s.as, tau);
    const VectorXd lhs = s.A * fd.qdd + d.bS;
    const VectorXd rhs = (d.S * d.N).transpose() * tau;
    worst = std::max(worst, (lhs - rhs).norm() / (1 + lhs.norm() + rhs.norm()));
    const MatrixXd Np = MatrixXd::Identity(s.nv, s.nv) - s.Js.transpose() * d.Lambda * s.Js * d.Ainv;  // as printed
    const VectorXd bp = Np.transpose() * s.b + s.Js.transpose() * d.Lambda * s.as;
    const VectorXd lhs_p = s.A * fd.qdd + bp, rhs_p = (d.S * Np).transpose() * tau;
    best_printed = std::min(best_printed, (lhs_p - rhs_p).norm() / (lhs_p.norm() + rhs_p.norm()));
  });
  EXPECT_TRUE(worst_below("eq. (2) corrected", worst, 1e-10));
  report("eq. (2) as printed: smallest relative error", best_printed);
  EXPECT_GT(best_printed, 1e-2);
}

// f and qdd from tau split into the tau = 0 part and the torque map, and match the KKT
// forward dynamics (f: the minimum-norm one for redundant supports).
TEST(ContactDynamics, ForcesAndAccelerationsFromTorqueMatchTheKktForwardDynamics) {
  double worst = 0;
  for_each_system([&](Support, const System& s, std::mt19937& rng) {
    ContactDynamics cd(s.nv, s.na, static_cast<int>(s.Js.rows()));
    ASSERT_TRUE(cd.compute(s.A, s.b, s.Js, s.as));
    const VectorXd tau = random_vector(s.na, rng, 10.0);
    VectorXd qdd(s.nv), f(s.Js.rows());
    cd.acceleration(tau, qdd);
    cd.contact_force(tau, f);
    const Kkt fd = kkt_forward_dynamics(s.A, s.b, s.Js, s.as, tau);
    const double scale = 1 + cd.B().norm() * tau.norm() + cd.force_map().norm() * tau.norm();
    worst = std::max({worst, (qdd - fd.qdd).norm() / scale, (f - fd.f).norm() / scale});
    // the equations of motion and the support constraint themselves
    const VectorXd eom = s.A * qdd + s.b - selection(s.nv, s.na).transpose() * tau - s.Js.transpose() * f;
    worst = std::max({worst, eom.norm() / (1 + s.A.norm() * scale), (s.Js * qdd + s.as).norm() / (1 + s.Js.norm() * scale)});
  });
  EXPECT_TRUE(worst_below("f, qdd vs KKT", worst, 1e-10));
}

TEST(ContactDynamics, TaskAccelerationIsAffineInTheTorque) {
  double worst = 0;
  for_each_system([&](Support, const System& s, std::mt19937& rng) {
    ContactDynamics cd(s.nv, s.na, static_cast<int>(s.Js.rows()));
    ASSERT_TRUE(cd.compute(s.A, s.b, s.Js, s.as));
    const MatrixXd J = random_matrix(5, s.nv, rng);
    const VectorXd a = random_vector(5, rng);
    const MatrixXd G = J * cd.B();
    const VectorXd mu = J * cd.qdd0() + a;
    const VectorXd tau = random_vector(s.na, rng, 10.0);
    const Kkt fd = kkt_forward_dynamics(s.A, s.b, s.Js, s.as, tau);
    worst = std::max(worst, (J * fd.qdd + a - (G * tau + mu)).norm() / (1 + G.norm() * tau.norm()));
  });
  EXPECT_TRUE(worst_below("e_dd = G tau + mu", worst, 1e-10));
}

TEST(ContactDynamics, DoubleSupportLeavesSixInternalTorquesThatAccelerateNothing) {
  std::mt19937 rng(7);
  const System s = random_system(Support::two_feet, rng);
  ContactDynamics cd(s.nv, s.na, 12);
  ASSERT_TRUE(cd.compute(s.A, s.b, s.Js, s.as));
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(cd.Phi());
  const VectorXd ev = es.eigenvalues();
  EXPECT_LT(ev.head(6).cwiseAbs().maxCoeff(), 1e-10 * ev.maxCoeff());
  EXPECT_GT(ev(6), 1e-6 * ev.maxCoeff());
  EXPECT_LT((cd.B() * es.eigenvectors().leftCols(6)).norm(), 1e-10 * cd.B().norm());
}

TEST(ContactDynamics, NoSupportIsTheFreeDynamics) {
  std::mt19937 rng(3);
  const System s = random_system(Support::one_foot, rng);
  ContactDynamics cd(s.nv, s.na, 0);
  ASSERT_TRUE(cd.compute(s.A, s.b, MatrixXd(0, s.nv), VectorXd(0)));
  const MatrixXd Ainv = s.A.inverse();
  EXPECT_LT(rel(cd.B(), Ainv.rightCols(s.na)), 1e-12);
  EXPECT_LT(rel(cd.qdd0(), -Ainv * s.b), 1e-12);
}

TEST(ContactDynamics, ANonPositiveInertiaIsReportedNotUsed) {
  std::mt19937 rng(3);
  System s = random_system(Support::one_foot, rng);
  s.A(0, 0) = -1.0;
  ContactDynamics cd(s.nv, s.na, 6);
  EXPECT_FALSE(cd.compute(s.A, s.b, s.Js, s.as));
}

TEST(ContactDynamics, BadSizesAtSetupSayWhichAndHowBig) {
  const auto message = [](auto&& make) { return message_of<std::invalid_argument>(make); };
  EXPECT_NE(message([] { ContactDynamics(0, 0, 0); }).find("nv (velocities) must be >= 1, got 0"), std::string::npos);
  EXPECT_NE(message([] { ContactDynamics(18, 20, 6); }).find("na (actuated joints) must be in [1, nv = 18], got 20"),
            std::string::npos);
  EXPECT_NE(message([] { ContactDynamics(18, 12, -1); }).find("contact_rows must be >= 0, got -1"), std::string::npos);
}

}  // namespace
}  // namespace sotvsa::sot::test
