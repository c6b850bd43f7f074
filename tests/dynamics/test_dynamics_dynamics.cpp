// Dynamics: RNEA, CRBA, the LTDL factorisation and forward dynamics, checked against one
// another through identities that any correct implementation satisfies, and against the
// potential and kinetic energies computed body by body.
#include <random>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "dynamics/math/aba.hpp"
#include "dynamics/math/cholesky.hpp"
#include "dynamics/math/configuration.hpp"
#include "dynamics/math/crba.hpp"
#include "dynamics/math/energy.hpp"
#include "dynamics/math/rnea.hpp"
#include "robots.hpp"

namespace sotvsa::dynamics::test {
namespace {

using DynamicsOn = RobotTest;
SOTVSA_ON_ROBOTS(DynamicsOn);

// Relative error |x - y| / max(1, |y|) in the max norm.
double rel(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  return (x - y).cwiseAbs().maxCoeff() / std::max(1.0, y.cwiseAbs().maxCoeff());
}

TEST_P(DynamicsOn, RneaEqualsMassMatrixTimesAccelerationPlusNonlinearEffects) {
  for (int trial = 0; trial < 5; ++trial) {
    randomize(2.0, 3.0);
    const Eigen::VectorXd tau = rnea(*model, *data, q, v, a);
    const Eigen::MatrixXd M = crba(*model, *data, q);
    const Eigen::VectorXd b = nonlinear_effects(*model, *data, q, v);
    EXPECT_LT(rel(M * a + b, tau), 1e-12);
  }
}

TEST_P(DynamicsOn, MassMatrixColumnsAreRneaResponsesToUnitAccelerations) {
  randomize();
  const Eigen::MatrixXd M = crba(*model, *data, q);
  const Eigen::VectorXd g = generalized_gravity(*model, *data, q);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model->nv);
  for (int k = 0; k < model->nv; ++k) {
    Eigen::VectorXd e = zero;
    e[k] = 1.0;
    const Eigen::VectorXd col = rnea(*model, *data, q, zero, e) - g;
    EXPECT_LT(rel(M.col(k), col), 1e-12) << "column " << k;
  }
}

TEST_P(DynamicsOn, NonlinearEffectsAtRestEqualGeneralizedGravity) {
  randomize();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model->nv);
  const Eigen::VectorXd b = nonlinear_effects(*model, *data, q, zero);
  const Eigen::VectorXd g = generalized_gravity(*model, *data, q);
  EXPECT_GT(g.norm(), 1.0);
  EXPECT_LT(rel(b, g), 1e-13);
}

TEST_P(DynamicsOn, GeneralizedGravityIsTheGradientOfPotentialEnergy) {
  randomize();
  const Eigen::VectorXd g = generalized_gravity(*model, *data, q);
  const double h = 1e-6;
  Eigen::VectorXd dv = Eigen::VectorXd::Zero(model->nv), qp(model->nq), qm(model->nq);
  Eigen::VectorXd fd(model->nv);
  for (int k = 0; k < model->nv; ++k) {
    dv.setZero();
    dv[k] = h;
    integrate(*model, q, dv, qp);
    integrate(*model, q, -dv, qm);
    fd[k] = (potential_energy(*model, *data, qp) - potential_energy(*model, *data, qm)) / (2 * h);
  }
  EXPECT_LT(rel(fd, g), 1e-7);
}

TEST_P(DynamicsOn, MassMatrixIsSymmetricPositiveDefinite) {
  for (int trial = 0; trial < 5; ++trial) {
    randomize();
    const Eigen::MatrixXd M = crba(*model, *data, q);
    EXPECT_EQ((M - M.transpose()).cwiseAbs().maxCoeff(), 0.0);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  }
}

TEST_P(DynamicsOn, HalfVelocityMassMatrixVelocityIsTheKineticEnergySummedOverBodies) {
  for (int trial = 0; trial < 5; ++trial) {
    randomize(2.0);
    const Eigen::MatrixXd M = crba(*model, *data, q);
    const double T = kinetic_energy(*model, *data, q, v);
    EXPECT_GT(T, 0.1);
    EXPECT_NEAR(0.5 * v.dot(M * v), T, 1e-12 * T);
  }
}

// Forward dynamics is checked two ways: its backward error (the torques that reproduce
// the computed accelerations, through RNEA) must be at rounding level, and its forward
// error within what the conditioning of M allows any backward-stable solver (iCub's M has
// a condition number ~1e8 because of its 0.07-0.1 kg wrist and neck links).
double condition_number(const Eigen::MatrixXd& M) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(M);
  return eig.eigenvalues().maxCoeff() / eig.eigenvalues().minCoeff();
}

TEST_P(DynamicsOn, AbaInvertsRnea) {
  for (int trial = 0; trial < 5; ++trial) {
    randomize(2.0, 3.0);
    const Eigen::VectorXd tau = rnea(*model, *data, q, v, a);
    const Eigen::VectorXd ddq = aba(*model, *data, q, v, tau);
    const double cond = condition_number(crba(*model, *data, q));
    EXPECT_LT(rel(rnea(*model, *data, q, v, ddq), tau), 1e-12);
    EXPECT_LT(rel(ddq, a), 1e-14 * cond);
  }
}

TEST_P(DynamicsOn, CholeskyForwardDynamicsInvertsRnea) {
  for (int trial = 0; trial < 5; ++trial) {
    randomize(2.0, 3.0);
    const Eigen::VectorXd tau = rnea(*model, *data, q, v, a);
    const Eigen::VectorXd ddq = forward_dynamics_cholesky(*model, *data, q, v, tau);
    const double cond = condition_number(data->M);
    EXPECT_LT(rel(rnea(*model, *data, q, v, ddq), tau), 1e-12);
    EXPECT_LT(rel(ddq, a), 1e-14 * cond);
  }
}

TEST_P(DynamicsOn, AbaAgreesWithCholeskyForwardDynamics) {
  randomize(2.0, 3.0);
  const Eigen::VectorXd tau = Eigen::VectorXd::Random(model->nv) * 10.0;
  const Eigen::VectorXd ddq_aba = aba(*model, *data, q, v, tau);
  const Eigen::VectorXd ddq_chol = forward_dynamics_cholesky(*model, *data, q, v, tau);
  EXPECT_LT(rel(ddq_aba, ddq_chol), 1e-14 * condition_number(data->M));
}

TEST_P(DynamicsOn, SparseLtdlSolveEqualsDenseSolve) {
  randomize();
  const Eigen::MatrixXd M = crba(*model, *data, q);
  ASSERT_TRUE(factorize_mass_matrix(*model, *data));
  Eigen::VectorXd x = Eigen::VectorXd::Random(model->nv);
  const Eigen::VectorXd dense = M.ldlt().solve(x);
  solve_mass_matrix(*model, *data, x);
  EXPECT_LT(rel(x, dense), 1e-10);
}

TEST_P(DynamicsOn, SparseLtdlFactorReproducesTheMassMatrix) {
  randomize();
  const Eigen::MatrixXd M = crba(*model, *data, q);
  ASSERT_TRUE(factorize_mass_matrix(*model, *data));
  const int nv = model->nv;
  Eigen::MatrixXd L = data->L.triangularView<Eigen::StrictlyLower>();
  L += Eigen::MatrixXd::Identity(nv, nv);
  const Eigen::MatrixXd rebuilt = L.transpose() * data->D.asDiagonal() * L;
  EXPECT_LT((rebuilt - M).cwiseAbs().maxCoeff(), 1e-12 * M.cwiseAbs().maxCoeff());
  const Eigen::VectorXd x = Eigen::VectorXd::Random(nv);
  Eigen::VectorXd y(nv);
  multiply_mass_matrix(*model, *data, x, y);
  EXPECT_LT(rel(y, M * x), 1e-12);
}

TEST_P(DynamicsOn, MassMatrixIsZeroBetweenDofsOfDifferentBranches) {
  randomize();
  const Eigen::MatrixXd M = crba(*model, *data, q);
  const auto& parent = model->parent_dof;
  auto supports = [&](int j, int k) {  // j is k or an ancestor of k
    for (int i = k; i >= 0; i = parent[i])
      if (i == j) return true;
    return false;
  };
  int zeros = 0;
  for (int j = 0; j < model->nv; ++j)
    for (int k = 0; k < model->nv; ++k)
      if (!supports(j, k) && !supports(k, j)) {
        EXPECT_EQ(M(j, k), 0.0);
        ++zeros;
      }
  EXPECT_GT(zeros, model->nv);  // a branched tree
}

// CRBA forms the free flyer's rows two columns at a time, the last one alone when the dofs
// under the free flyer are odd in number: both paths, on hand-built trees of 1 to 5
// revolute joints (the third starts a second branch), against RNEA's unit responses.
TEST(DynamicsOnHandBuiltTrees, MassMatrixColumnsAreRneaResponsesForAnyCountUnderAFreeFlyer) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto random_vector = [&] { return Vector3(u(rng), u(rng), u(rng)); };
  auto inertia = [&] {
    const Matrix3 A = Matrix3::Identity() + 0.5 * skew(random_vector());
    return Inertia::from_com(1.0 + 0.5 * u(rng), random_vector(), A * A.transpose());
  };
  for (int joints = 1; joints <= 5; ++joints) {
    Model tree;
    const int root = tree.add_body(0, JointType::free_flyer, Transform::identity(), inertia(),
                                   "base", "root_joint");
    int parent = root;
    for (int j = 0; j < joints; ++j) {
      const Transform X{Eigen::AngleAxisd(3.0 * u(rng), random_vector().normalized()).matrix(),
                        random_vector()};
      parent = tree.add_body(j == 2 ? root : parent, JointType::revolute, X, inertia(),
                             "link" + std::to_string(j), "joint" + std::to_string(j));
    }
    Data d(tree);
    Eigen::VectorXd qt(tree.nq);
    random_configuration(tree, rng, qt);
    const Eigen::MatrixXd M = crba(tree, d, qt);
    const Eigen::VectorXd none = Eigen::VectorXd::Zero(tree.nv);
    const Eigen::VectorXd g = rnea(tree, d, qt, none, none);
    for (int k = 0; k < tree.nv; ++k) {
      const Eigen::VectorXd response = rnea(tree, d, qt, none, Eigen::VectorXd::Unit(tree.nv, k)) - g;
      EXPECT_LT(rel(M.col(k), response), 1e-12) << joints << " joints, column " << k;
    }
  }
}

}  // namespace
}  // namespace sotvsa::dynamics::test
