// ConstrainedInverseDynamics' regularisation `torque_and_moments` (docs/hqp.md sec. 6.13):
// tau = 0 with each sole's moments at its rectangle's centre weighted in the last level.
// On a toy biped whose two 2-joint legs cannot feel every direction of their soles'
// wrenches (tau = 0 leaves 2 of the 6 internal-force directions free, as a near-singular
// leg would), against references that do not come from the solver's code:
//  - the dense KKT system of the regularised problem (min |tau|^2 + c^2 sum |n_c|^2 over
//    the wrenches that satisfy Newton-Euler), with the moments transported in world axes;
//  - a cold solve in a fresh workspace (the answer must not depend on where a solve starts).
// With tau = 0 alone the same perturbed warm start gives another answer: the free
// direction the test is about exists.
#include "sot/math/constrained_inverse_dynamics.hpp"

#include "hqp_reference.hpp"
#include "random_systems.hpp"

#include "allocation_counter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <vector>

namespace sotvsa::sot::test {
namespace {

using Wrench = Eigen::Matrix<double, 6, 1>;
constexpr int kNv = 10, kNa = 4;

Eigen::Matrix3d skew(const Eigen::Vector3d& p) {
  Eigen::Matrix3d P;
  P << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
  return P;
}

// A floating base and two legs of 2 joints each; sole s is rigidly carried by the base and
// by leg s's joints (world-aligned sole Jacobians [I, -[p]x; 0, I] on the base), so the
// soles fix qdd and Newton-Euler fixes the total wrench: the split is what remains.
struct ToyBiped {
  MatrixXd A;
  VectorXd b, qdd0;
  MatrixXd J[2];
  VectorXd drift[2];
  Eigen::Matrix3d R[2];
  SoleGeometry geometry;

  explicit ToyBiped(std::mt19937& rng) {
    const MatrixXd G = random_matrix(kNv, kNv, rng);
    A = G * G.transpose() + kNv * MatrixXd::Identity(kNv, kNv);
    qdd0 = random_vector(kNv, rng, 0.1);
    geometry.length = 0.4;  // roomy: nothing binds in the first tests
    geometry.width = 0.3;
    geometry.friction = 1.0;
    VectorXd w_nominal(12);  // 250 N straight up at each rectangle's centre
    for (int s = 0; s < 2; ++s) {
      J[s] = MatrixXd::Zero(6, kNv);
      const Eigen::Vector3d p(0.02 * s, s == 0 ? -0.1 : 0.1, -0.8);
      J[s].topLeftCorner<3, 3>().setIdentity();
      J[s].block<3, 3>(0, 3) = -skew(p);
      J[s].block<3, 3>(3, 3).setIdentity();
      J[s].block(0, 6 + 2 * s, 6, 2) = random_matrix(6, 2, rng, 0.5);
      drift[s] = -J[s] * qdd0;  // consistent: the soles' rows hold at qdd0
      R[s] = Eigen::AngleAxisd(0.05 * (s + 1), Eigen::Vector3d(1, 2, 0).normalized()).toRotationMatrix();
      const Eigen::Vector3d f = R[s] * Eigen::Vector3d(0.0, 0.0, 250.0);
      w_nominal.segment<3>(6 * s) = f;
      w_nominal.segment<3>(6 * s + 3) = (R[s] * Eigen::Vector3d(geometry.center_x, geometry.center_y, 0.0)).cross(f);
    }
    // the dynamics with zero torque at qdd0 and w_nominal, perturbed: the answer is near
    // w_nominal but not at it
    b = -A * qdd0 + random_vector(kNv, rng, 2.0);
    for (int s = 0; s < 2; ++s) b += J[s].transpose() * w_nominal.segment<6>(6 * s);
  }

  void fill(ConstrainedInverseDynamics& id) const {
    for (int s = 0; s < 2; ++s) {
      id.sole(s).J = J[s];
      id.sole(s).drift = drift[s];
      id.sole(s).R = R[s];
      id.sole(s).geometry = geometry;
    }
    id.task(0).J = MatrixXd::Identity(2, kNv);  // qdd is fixed by the soles: the task changes nothing
    id.task(0).drift.setZero();
    id.task(0).set_reference(Eigen::Vector2d(0.3, -0.2));
  }
};

// The moments at the rectangle's centre in the sole's axes, as a 3 x 6 map of the wrench at
// the sole frame's origin in world axes: n_c = R' (n - (R c) x f).
Eigen::Matrix<double, 3, 6> centre_moment_map(const SoleGeometry& g, const Eigen::Matrix3d& R) {
  Eigen::Matrix<double, 3, 6> N;
  const Eigen::Vector3d c_world = R * Eigen::Vector3d(g.center_x, g.center_y, 0.0);
  N.leftCols<3>() = -R.transpose() * skew(c_world);
  N.rightCols<3>() = R.transpose();
  return N;
}

// min |tau(w)|^2 + c^2 sum_s |N_s w_s|^2  s.t. J_u' w = A_u qdd0 + b_u, at qdd = qdd0, by its
// dense KKT system (the wrenches; unique when c > 0).
VectorXd dense_reference(const ToyBiped& t, double c) {
  const int nb = kNv - kNa;
  MatrixXd Ju_t(nb, 12), Ja_t(kNa, 12), Nm = MatrixXd::Zero(6, 12);
  for (int s = 0; s < 2; ++s) {
    Ju_t.middleCols(6 * s, 6) = t.J[s].leftCols(nb).transpose();
    Ja_t.middleCols(6 * s, 6) = t.J[s].rightCols(kNa).transpose();
    Nm.block<3, 6>(3 * s, 6 * s) = c * centre_moment_map(t.geometry, t.R[s]);
  }
  const VectorXd tau0 = t.A.bottomRows(kNa) * t.qdd0 + t.b.tail(kNa);  // tau = tau0 - Ja' w
  const VectorXd rhs_u = t.A.topRows(nb) * t.qdd0 + t.b.head(nb);
  const MatrixXd H = Ja_t.transpose() * Ja_t + Nm.transpose() * Nm;
  MatrixXd K = MatrixXd::Zero(12 + nb, 12 + nb);
  K.topLeftCorner(12, 12) = H;
  K.topRightCorner(12, nb) = Ju_t.transpose();
  K.bottomLeftCorner(nb, 12) = Ju_t;
  VectorXd r(12 + nb);
  r.head(12) = Ja_t.transpose() * tau0;
  r.tail(nb) = rhs_u;
  return K.fullPivLu().solve(r).head(12);
}

TEST(WrenchRegularisation, TheWeightedMomentsMakeTheWrenchesUniqueWhereTauZeroLeavesThemFree) {
  std::mt19937 rng(11);
  int cases = 0;
  double free_spread = 0.0, worst_unique = 0.0, worst_reference = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const ToyBiped toy(rng);
    for (const Regularisation reg : {Regularisation::torque, Regularisation::torque_and_moments}) {
      ConstrainedInverseDynamics id(kNv, kNa, 2, {2}, reg);
      id.moment_weight() = 0.3;
      toy.fill(id);
      ASSERT_TRUE(id.solve(toy.A, toy.b));
      ASSERT_EQ(id.status(), HqpStatus::optimal) << "trial " << trial;
      if (reg == Regularisation::torque_and_moments) {  // so that the dense reference is the optimum
        ASSERT_EQ(id.workspace().active_inequalities(id.problem()), 0) << "trial " << trial << ": a bound binds";
      }
      EXPECT_LT((id.qdd() - toy.qdd0).norm(), 1e-9 * (1.0 + toy.qdd0.norm()));
      const VectorXd w1 = id.wrench();
      // the same problem from a perturbed warm start
      id.workspace().x += random_vector(id.workspace().x.size(), rng, 5.0);
      ASSERT_TRUE(id.solve(toy.A, toy.b));
      const double spread = (id.wrench() - w1).norm() / (1.0 + w1.norm());
      if (reg == Regularisation::torque) {
        free_spread = std::max(free_spread, spread);
        continue;
      }
      const VectorXd ref = dense_reference(toy, 0.3);
      const double e_ref = (w1 - ref).norm() / (1.0 + ref.norm());
      EXPECT_LT(spread, 1e-10) << "trial " << trial << ": another start, another answer";
      EXPECT_LT(e_ref, 1e-10) << "trial " << trial << ": not the regularised problem's optimum";
      worst_unique = std::max(worst_unique, spread);
      worst_reference = std::max(worst_reference, e_ref);
      ++cases;
    }
  }
  EXPECT_EQ(cases, 20);
  EXPECT_GT(free_spread, 1e-3) << "tau = 0 alone should leave a free direction here (else the test proves nothing)";
  std::printf("torque_and_moments: perturbed warm start moves the wrenches by %.1e, dense KKT reference %.1e "
              "(relative); tau = 0 alone: %.2e\n", worst_unique, worst_reference, free_spread);
}

// Along a moving reference (a lateral moment on the base growing over 120 ticks until the
// soles' CoPs reach their bounds), each warm solve equals a cold solve in a fresh workspace
// and meets the KKT conditions of every level, and no tick's change of the wrenches is out
// of line with the others (a jump along a free direction would be): the largest step is
// within 3 times the median one.
TEST(WrenchRegularisation, TheWrenchesFollowAMovingReferenceContinuously) {
  std::mt19937 rng(12);
  ToyBiped toy(rng);
  toy.geometry.length = 0.23;
  toy.geometry.width = 0.136;
  toy.geometry.cop_region = CopRegion::diamond;
  toy.geometry.min_corner_force = 10.0;
  ConstrainedInverseDynamics id(kNv, kNa, 2, {2}, Regularisation::torque_and_moments);
  id.moment_weight() = 0.3;
  const VectorXd b0 = toy.b;
  std::vector<double> steps;
  VectorXd w_prev;
  int active_ticks = 0;
  double worst_cold = 0.0;
  const int ticks = 120;
  for (int k = 0; k <= ticks; ++k) {
    toy.b = b0;
    toy.b(3) += 60.0 * k / ticks;  // a roll moment on the base [N m]
    toy.fill(id);
    ASSERT_TRUE(id.solve(toy.A, toy.b)) << "tick " << k;
    ASSERT_EQ(id.status(), HqpStatus::optimal) << "tick " << k;
    for (int l = 0; l < id.problem().levels(); ++l)
      EXPECT_TRUE(kkt_holds_nnls(id.problem(), id.workspace().x, l, 1e-8)) << "tick " << k << " level " << l;
    ConstrainedInverseDynamics cold(kNv, kNa, 2, {2}, Regularisation::torque_and_moments);
    cold.moment_weight() = 0.3;
    toy.fill(cold);
    ASSERT_TRUE(cold.solve(toy.A, toy.b));
    const double e = (cold.wrench() - id.wrench()).norm() / (1.0 + id.wrench().norm());
    worst_cold = std::max(worst_cold, e);
    EXPECT_LT(e, 1e-9) << "tick " << k << ": the warm solve is not the cold one";
    if (id.workspace().active_inequalities(id.problem()) > 0) ++active_ticks;
    if (k > 0) steps.push_back((id.wrench() - w_prev).norm());
    w_prev = id.wrench();
  }
  EXPECT_GT(active_ticks, 10) << "the ramp should take the CoPs to their bounds";
  EXPECT_LT(active_ticks, ticks) << "and start inside them";
  std::vector<double> sorted = steps;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2], largest = sorted.back();
  EXPECT_LT(largest, 3.0 * median) << "a jump of the wrenches along the ramp";
  std::printf("moving reference: %d of %d ticks with a bound active; wrench steps median %.3g, largest %.3g; "
              "warm vs cold %.1e\n", active_ticks, ticks + 1, median, largest, worst_cold);
}

TEST(WrenchRegularisation, ASolveAllocatesNothing) {
  std::mt19937 rng(13);
  const ToyBiped toy(rng);
  ConstrainedInverseDynamics id(kNv, kNa, 2, {2}, Regularisation::torque_and_moments);
  toy.fill(id);
  ASSERT_TRUE(id.solve(toy.A, toy.b));
  long allocations = 0;
  {
    sotvsa::test::AllocationCounter counter;
    id.moment_weight() = 0.5;
    id.solve(toy.A, toy.b);
    id.workspace().reset();
    id.solve(toy.A, toy.b);
    id.sole(1).active = false;
    id.solve(toy.A, toy.b);
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0);
  id.moment_weight() = -1.0;  // invalid: the last good outputs are kept
  EXPECT_FALSE(id.solve(toy.A, toy.b));
  EXPECT_EQ(id.status(), HqpStatus::invalid_input);
}

}  // namespace
}  // namespace sotvsa::sot::test
