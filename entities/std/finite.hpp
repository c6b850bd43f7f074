// Parameter checks for values that must be finite. A NaN or an infinite gain, frequency,
// time or coefficient makes every later output NaN or inf with no error anywhere
// (Sine.frequency = 0/0 was accepted): it is refused when set, the value named by the
// kernel's refusal message ("cannot set s.frequency to nan: ...").
#pragma once

#include "sotvsa/kernel/error.hpp"

#include <Eigen/Core>

#include <cmath>
#include <functional>

namespace sotvsa::std_entities {

inline void check_finite(double v) {
  if (!std::isfinite(v)) throw Error("it must be a finite number");
}

template <class Derived>
void check_all_finite(const Eigen::MatrixBase<Derived>& m) {
  if (!m.allFinite()) throw Error("every element must be a finite number");
}

// A time that may be infinite (a step at inf never comes) but not NaN.
inline void check_not_nan(double v) {
  if (std::isnan(v)) throw Error("it must be a number (inf is allowed: never, -inf: always)");
}

}  // namespace sotvsa::std_entities
