// Configuration space: integrate / difference on the free flyer's SE(3), neutral, random
// and clamped configurations; the fast sincos used by every joint transform (one angle or
// a batch); the proper-rotation inertia transform of crba.
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "dynamics/math/configuration.hpp"
#include "dynamics/math/kinematics.hpp"
#include "dynamics/math/sincos.hpp"
#include "dynamics/math/spatial.hpp"
#include "robots.hpp"

namespace sotvsa::dynamics::test {
namespace {

using ConfigurationOn = RobotTest;
SOTVSA_ON_ROBOTS(ConfigurationOn);

TEST_P(ConfigurationOn, DifferenceOfIntegrateRecoversTheVelocity) {
  randomize(2.0);
  Eigen::VectorXd q1(model->nq), d(model->nv);
  integrate(*model, q, v, q1);
  difference(*model, q, q1, d);
  EXPECT_LT((d - v).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_P(ConfigurationOn, IntegrateOfDifferenceRecoversTheConfiguration) {
  randomize();
  Eigen::VectorXd q1(model->nq), d(model->nv), back(model->nq);
  random_configuration(*model, rng, q1);
  difference(*model, q, q1, d);
  integrate(*model, q, d, back);
  // Compare placements rather than raw q (q and -q are the same rotation).
  Data d0(*model), d1(*model);
  forward_kinematics(*model, d0, q1);
  forward_kinematics(*model, d1, back);
  for (int i = 1; i < model->nbodies(); ++i) {
    EXPECT_LT((d0.oMi[i].R - d1.oMi[i].R).norm(), 1e-12);
    EXPECT_LT((d0.oMi[i].p - d1.oMi[i].p).norm(), 1e-12);
  }
}

TEST_P(ConfigurationOn, IntegratingMovesTheFreeFlyerAlongItsConstantBodyTwist) {
  // q (+) v = q (+) v/2 (+) v/2: exact for the exponential of a constant twist.
  randomize(2.0);
  Eigen::VectorXd once(model->nq), half(model->nq), twice(model->nq);
  integrate(*model, q, v, once);
  integrate(*model, q, 0.5 * v, half);
  integrate(*model, half, 0.5 * v, twice);
  EXPECT_LT((once.head<3>() - twice.head<3>()).norm(), 1e-12);
  const Eigen::Quaterniond r1(once[6], once[3], once[4], once[5]);
  const Eigen::Quaterniond r2(twice[6], twice[3], twice[4], twice[5]);
  EXPECT_NEAR(std::abs(r1.dot(r2)), 1.0, 1e-12);
}

TEST_P(ConfigurationOn, FreeFlyerVelocityIsTheRootTwistInTheRootFrame) {
  randomize();
  Data d(*model);
  forward_kinematics(*model, d, q, v);
  EXPECT_LT((d.v[1].vector() - v.head<6>()).norm(), 1e-15);
  // ... and a small step along it moves the root origin by R v_lin dt.
  const double h = 1e-7;
  Eigen::VectorXd q1(model->nq);
  integrate(*model, q, h * v, q1);
  const Transform M0 = d.oMi[1];
  forward_kinematics(*model, d, q1);
  EXPECT_LT(((d.oMi[1].p - M0.p) / h - M0.R * v.head<3>()).norm(), 1e-6);
}

TEST_P(ConfigurationOn, NeutralHasZeroJointsAndTheIdentityRotation) {
  const Eigen::VectorXd qn = neutral(*model);
  EXPECT_EQ(qn.head<6>().norm(), 0.0);
  EXPECT_EQ(qn[6], 1.0);
  EXPECT_EQ(qn.tail(model->nq - 7).norm(), 0.0);
}

TEST_P(ConfigurationOn, RandomConfigurationsAreWithinLimitsWithUnitQuaternions) {
  for (int trial = 0; trial < 50; ++trial) {
    random_configuration(*model, rng, q);
    EXPECT_NEAR(q.segment<4>(3).norm(), 1.0, 1e-15);
    for (int k = 7; k < model->nq; ++k) {
      EXPECT_GE(q[k], model->lower_position[k]);
      EXPECT_LE(q[k], model->upper_position[k]);
    }
  }
}

TEST_P(ConfigurationOn, ClampingBringsEveryJointIntoItsLimitsAndNormalisesTheQuaternion) {
  randomize();
  q.tail(model->nq - 7).setConstant(100.0);
  q[7] = -100.0;
  q.segment<4>(3) *= 3.0;
  clamp_to_limits(*model, q);
  EXPECT_EQ(q[7], model->lower_position[7]);
  for (int k = 8; k < model->nq; ++k) EXPECT_EQ(q[k], model->upper_position[k]);
  EXPECT_NEAR(q.segment<4>(3).norm(), 1.0, 1e-15);
}

TEST(Se3, LogIsTheInverseOfExp) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 100; ++trial) {
    const Motion tw{Vector3(u(rng), u(rng), u(rng)), Vector3(u(rng), u(rng), u(rng))};
    EXPECT_LT((log6(exp6(tw)).vector() - tw.vector()).norm(), 1e-12);
  }
  const Motion tiny{Vector3(1e-9, 0, 2e-9), Vector3(0, 3e-10, 0)};
  EXPECT_LT((log6(exp6(tiny)).vector() - tiny.vector()).norm(), 1e-20);
}

TEST(Se3, ExpOfAPureRotationAboutZIsTheRotationMatrix) {
  const Transform X = exp6(Motion{Vector3::Zero(), Vector3(0, 0, 0.7)});
  EXPECT_LT((X.R - Eigen::AngleAxisd(0.7, Vector3::UnitZ()).toRotationMatrix()).norm(), 1e-15);
  EXPECT_LT(X.p.norm(), 1e-16);
}

TEST(FastSincos, AgreesWithTheLibraryToTwoUlpsOverJointAngleRanges) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  double worst = 0.0;
  for (int k = 0; k < 200000; ++k) {
    const double x = k < 100000 ? u(rng) : u(rng) * 1e-3;
    double s, c;
    sincos_fast(x, s, c);
    // Error in units of the spacing of doubles at 1 (absolute, since |sin|, |cos| <= 1).
    worst = std::max({worst, std::abs(s - std::sin(x)), std::abs(c - std::cos(x))});
  }
  EXPECT_LT(worst, 2 * std::numeric_limits<double>::epsilon());
}

TEST(FastSincos, IsExactAtZeroAndFallsBackForHugeOrNonFiniteAngles) {
  double s, c;
  sincos_fast(0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
  sincos_fast(1e7, s, c);
  EXPECT_EQ(s, std::sin(1e7));
  EXPECT_EQ(c, std::cos(1e7));
  sincos_fast(std::nan(""), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}

// The batch (vectorized) form gives the scalar form's values bit for bit, the fallback
// angles included, wherever they sit in the batch; and the library's to two ulps.
TEST(FastSincos, TheBatchGivesTheScalarValuesAndTheFallbacks) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  std::vector<double> x(37);
  for (double& xi : x) xi = u(rng);
  x[0] = 0.0;
  x[3] = 1e7;
  x[10] = -1e5;
  x[17] = std::nan("");
  x[36] = std::numeric_limits<double>::infinity();
  std::vector<double> s(x.size()), c(x.size());
  sincos_fast_batch(x.data(), s.data(), c.data(), static_cast<int>(x.size()));
  for (std::size_t i = 0; i < x.size(); ++i) {
    double si, ci;
    sincos_fast(x[i], si, ci);
    if (std::isnan(si)) {
      EXPECT_TRUE(std::isnan(s[i]) && std::isnan(c[i])) << "angle " << x[i];
      continue;
    }
    EXPECT_EQ(s[i], si) << "angle " << x[i];
    EXPECT_EQ(c[i], ci) << "angle " << x[i];
    EXPECT_LE(std::abs(s[i] - std::sin(x[i])), 2 * std::numeric_limits<double>::epsilon());
    EXPECT_LE(std::abs(c[i] - std::cos(x[i])), 2 * std::numeric_limits<double>::epsilon());
  }
}

// Inertia::transformed_proper and transform_proper_into (orthogonality identities)
// against the 6x6 closed form X^-T Y X^-1 (A = the motion action matrix of X), on random
// placements and inertias.
TEST(Spatial, ProperTransformOfAnInertiaMatchesTheSixBySixCongruence) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double worst = 0.0;
  for (int k = 0; k < 1000; ++k) {
    Transform X;
    X.R = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    X.p = 2.0 * Vector3(u(rng), u(rng), u(rng));
    const Matrix3 Q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    const Vector3 d(0.1 + std::abs(u(rng)), 0.1 + std::abs(u(rng)), 0.05);  // principal moments
    const Inertia Y = Inertia::from_com(1.0 + 5.0 * std::abs(u(rng)), Vector3(u(rng), u(rng), u(rng)),
                                        Q * d.asDiagonal() * Q.transpose());
    const Matrix6 Ainv = X.action_matrix().inverse();
    const Matrix6 expected = Ainv.transpose() * Y.matrix() * Ainv;
    const Matrix6 got = Y.transformed_proper(X).matrix();
    // The in-place form the per-body loops use, into an inertia holding garbage: it must
    // write every member.
    Inertia into{-7.0, Vector3::Constant(-7.0), Matrix3::Constant(-7.0)};
    Y.transform_proper_into(X, into);
    const Matrix6 got_into = into.matrix();
    const double scale = expected.cwiseAbs().maxCoeff();
    worst = std::max(worst, (got - expected).cwiseAbs().maxCoeff() / scale);
    worst = std::max(worst, (got_into - expected).cwiseAbs().maxCoeff() / scale);
    EXPECT_EQ(got, got.transpose());
    EXPECT_EQ(got_into, got_into.transpose());
  }
  EXPECT_LT(worst, 1e-14);
}

}  // namespace
}  // namespace sotvsa::dynamics::test
