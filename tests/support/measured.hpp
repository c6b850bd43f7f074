// The figures a test measures against an independent reference: each worst case printed
// as "[measured] what: worst" (the figures the docs quote) and, where the test bounds it,
// required below its bound in the same call:
//   EXPECT_TRUE(worst_below("level 1 vs enumeration (relative)", worst, 1e-11));
#pragma once

#include <gtest/gtest.h>

#include <cstdio>

namespace sotvsa::test {

inline void report(const char* what, double worst) { std::printf("[measured] %s: %.3g\n", what, worst); }

// A failure names the figure, its worst and the bound (a NaN fails).
inline ::testing::AssertionResult worst_below(const char* what, double worst, double bound) {
  report(what, worst);
  if (worst < bound) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << what << ": worst " << worst << ", not below " << bound;
}

}  // namespace sotvsa::test
