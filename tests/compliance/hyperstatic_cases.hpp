// Double-support cases for the hyperstatic tests: the task compliance that a Gamma gives
// through SupportLifting (the forward map of the code under test, used to build targets
// that some Gamma achieves exactly; the tests check it against KKT statics separately).
#pragma once

#include "compliance_references.hpp"

#include "compliance/math/support_lifting.hpp"

#include <gtest/gtest.h>

#include <random>

namespace compliance_test {

// The size of the random double supports: a floating base and two legs of 6 joints.
constexpr int kNa = 12, kNv = 18;

// C D_Gamma C^T with C = J lifted on the (already computed) support.
inline MatrixXd hyperstatic_gamma(sotvsa::compliance::SupportLifting& lifting, const MatrixXd& J,
                                  const VectorXd& Gamma) {
  lifting.set_hyperstatic_compliance(Gamma);
  MatrixXd C(J.rows(), Gamma.size());
  lifting.lift(J, C);
  return C * Gamma.asDiagonal() * C.transpose();
}

// A random double support (two feet: J_S 12 x nv, of full row rank, so hyperstatic) with a
// random 6-D task J, and the support's lifting computed (kind says what it found).
struct DoubleSupportCase {
  DoubleSupportCase(int nv, int na, std::mt19937& rng)
      : JS(random_matrix(12, nv, rng)), J(random_matrix(6, nv, rng)), lifting(nv, na, 12), kind(lifting.compute(JS)) {}
  MatrixXd JS, J;
  sotvsa::compliance::SupportLifting lifting;
  sotvsa::compliance::SupportKind kind;
};

// Runs body(c, trial) on `trials` random double supports drawn from rng, each checked
// hyperstatic first; stops at the first fatal failure (an ASSERT in body or here).
template <class Body>
void for_random_double_supports(std::mt19937& rng, int trials, int nv, int na, Body body) {
  for (int trial = 0; trial < trials && !::testing::Test::HasFatalFailure(); ++trial) {
    DoubleSupportCase c(nv, na, rng);
    ASSERT_EQ(c.kind, sotvsa::compliance::SupportKind::hyperstatic) << "trial " << trial;
    body(c, trial);
  }
}

}  // namespace compliance_test
