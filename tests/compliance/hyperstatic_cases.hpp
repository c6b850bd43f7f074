// Double-support cases for the hyperstatic tests: the task compliance that a Gamma gives
// through SupportLifting (the forward map of the code under test, used to build targets
// that some Gamma achieves exactly; the tests check it against KKT statics separately).
#pragma once

#include "compliance_references.hpp"

#include "compliance/math/support_lifting.hpp"

namespace compliance_test {

// C D_Gamma C^T with C = J lifted on the (already computed) support.
inline MatrixXd hyperstatic_gamma(sotvsa::compliance::SupportLifting& lifting, const MatrixXd& J,
                                  const VectorXd& Gamma) {
  lifting.set_hyperstatic_compliance(Gamma);
  MatrixXd C(J.rows(), Gamma.size());
  lifting.lift(J, C);
  return C * Gamma.asDiagonal() * C.transpose();
}

}  // namespace compliance_test
