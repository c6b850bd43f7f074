// SymmetricEigen against Eigen's SelfAdjointEigenSolver and against the definition
// (A V = V diag(lambda), V orthonormal, ascending lambda), on random, rank-deficient,
// repeated-eigenvalue and badly scaled matrices; and its reason to exist: it allocates
// nothing where Eigen's solver does.
#include "sot/math/symmetric_eigen.hpp"

#include "allocation_counter.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using sotvsa::sot::SymmetricEigen;

MatrixXd random_symmetric(int n, std::mt19937& rng) {
  std::normal_distribution<double> d;
  MatrixXd A(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i <= j; ++i) A(i, j) = A(j, i) = d(rng);
  return A;
}

// The definition, to rounding: residual and orthonormality relative to |A|.
void expect_decomposes(const MatrixXd& A, const SymmetricEigen& eig) {
  const Eigen::Index n = A.rows();
  const VectorXd& lambda = eig.eigenvalues();
  const MatrixXd& V = eig.eigenvectors();
  const double norm = std::max(A.norm(), std::numeric_limits<double>::min());
  const double tol = 1e-13 * std::max<Eigen::Index>(n, 1);
  EXPECT_LE((A * V - V * lambda.asDiagonal()).norm(), tol * norm) << "n = " << n;
  EXPECT_LE((V.transpose() * V - MatrixXd::Identity(n, n)).norm(), tol) << "n = " << n;
  for (Eigen::Index k = 1; k < n; ++k) EXPECT_LE(lambda(k - 1), lambda(k)) << "not ascending at " << k;
}

TEST(SymmetricEigen, EqualsEigensSolverOnRandomMatrices) {
  std::mt19937 rng(7);
  for (int n : {1, 2, 3, 4, 6, 12, 30, 36, 60}) {
    const MatrixXd A = random_symmetric(n, rng);
    SymmetricEigen eig(n);
    ASSERT_TRUE(eig.compute(A)) << "n = " << n;
    expect_decomposes(A, eig);
    // The same algorithm through the same routines: the same numbers (bitwise, measured
    // with this compiler; asserted to rounding), eigenvectors included.
    const Eigen::SelfAdjointEigenSolver<MatrixXd> reference(A);
    EXPECT_LE((eig.eigenvalues() - reference.eigenvalues()).cwiseAbs().maxCoeff(), 1e-13 * A.norm()) << "n = " << n;
    EXPECT_LE((eig.eigenvectors() - reference.eigenvectors()).cwiseAbs().maxCoeff(), 1e-12) << "n = " << n;
  }
}

TEST(SymmetricEigen, FindsTheNullSpaceOfARankDeficientPsdMatrix) {
  std::mt19937 rng(8);
  std::normal_distribution<double> d;
  MatrixXd G(12, 4);  // rank 4
  for (double& g : G.reshaped()) g = d(rng);
  const MatrixXd A = G * G.transpose();
  SymmetricEigen eig(12);
  ASSERT_TRUE(eig.compute(A));
  expect_decomposes(A, eig);
  EXPECT_LE(eig.eigenvalues().head(8).cwiseAbs().maxCoeff(), 1e-13 * A.norm());
  EXPECT_GT(eig.eigenvalues()(8), 1e-3 * A.norm());
  // The first 8 eigenvectors are orthogonal to G's range.
  EXPECT_LE((G.transpose() * eig.eigenvectors().leftCols(8)).norm(), 1e-12 * G.norm());
}

TEST(SymmetricEigen, RepeatedEigenvaluesStillGiveAnOrthonormalBasis) {
  std::mt19937 rng(9);
  const MatrixXd R = Eigen::HouseholderQR<MatrixXd>(random_symmetric(10, rng)).householderQ();
  VectorXd spectrum(10);
  spectrum << 1, 1, 1, 2, 2, 5, 5, 5, 5, 9;
  const MatrixXd A = R * spectrum.asDiagonal() * R.transpose();
  SymmetricEigen eig(10);
  ASSERT_TRUE(eig.compute(A));
  expect_decomposes(A, eig);
  EXPECT_LE((eig.eigenvalues() - spectrum).cwiseAbs().maxCoeff(), 1e-13 * 9 * 10);
  SymmetricEigen identity(5);
  ASSERT_TRUE(identity.compute(MatrixXd::Identity(5, 5)));
  expect_decomposes(MatrixXd::Identity(5, 5), identity);
}

TEST(SymmetricEigen, ReadsOnlyTheLowerTriangle) {
  std::mt19937 rng(10);
  const MatrixXd A = random_symmetric(8, rng);
  MatrixXd garbled = A;
  garbled.triangularView<Eigen::StrictlyUpper>().setConstant(std::numeric_limits<double>::quiet_NaN());
  SymmetricEigen eig(8);
  ASSERT_TRUE(eig.compute(garbled));
  expect_decomposes(A, eig);
}

TEST(SymmetricEigen, SurvivesExtremeScales) {
  std::mt19937 rng(11);
  for (double s : {1e-300, 1e300}) {
    const MatrixXd A = s * random_symmetric(6, rng);
    SymmetricEigen eig(6);
    ASSERT_TRUE(eig.compute(A)) << "scale " << s;
    ASSERT_TRUE(eig.eigenvalues().allFinite()) << "scale " << s;
    expect_decomposes(A, eig);
  }
  SymmetricEigen zero(4);
  ASSERT_TRUE(zero.compute(MatrixXd::Zero(4, 4)));
  EXPECT_EQ(zero.eigenvalues().cwiseAbs().maxCoeff(), 0.0);
  expect_decomposes(MatrixXd::Zero(4, 4), zero);
}

TEST(SymmetricEigen, RefusesNonFiniteEntriesAndWrongSizes) {
  MatrixXd A = MatrixXd::Identity(4, 4);
  A(3, 1) = std::numeric_limits<double>::quiet_NaN();
  SymmetricEigen eig(4);
  EXPECT_FALSE(eig.compute(A));
  A(3, 1) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(eig.compute(A));
  EXPECT_FALSE(eig.compute(MatrixXd::Identity(5, 5)));
  EXPECT_TRUE(eig.compute(MatrixXd::Identity(4, 4)));  // and it recovers
  SymmetricEigen empty;
  EXPECT_TRUE(empty.compute(MatrixXd(0, 0)));
}

TEST(SymmetricEigen, AllocatesNothingWhereEigensSolverDoes) {
  std::mt19937 rng(12);
  // 60: past the 48 columns where Eigen applies Householder sequences by blocks.
  for (int n : {2, 30, 60}) {
    const MatrixXd A = random_symmetric(n, rng), B = random_symmetric(n, rng);
    SymmetricEigen eig(n);
    ASSERT_TRUE(eig.compute(A));
    bool ok = false;
    EXPECT_EQ(sotvsa::test::allocations_during([&] { ok = eig.compute(B); }), 0) << "n = " << n;
    EXPECT_TRUE(ok);
    expect_decomposes(B, eig);
  }
  const MatrixXd A = random_symmetric(30, rng), B = random_symmetric(30, rng);
  // Eigen's own solver, sized beforehand as ContactDynamics did: the counter sees it.
  Eigen::SelfAdjointEigenSolver<MatrixXd> eigen_solver(30);
  eigen_solver.compute(A);
  EXPECT_GT(sotvsa::test::allocations_during([&] { eigen_solver.compute(B); }), 0);
}

}  // namespace
