// The allocation counter itself: the allocation tests of every module pass only if it
// sees what a tick allocates, in a plain build and under a sanitizer alike (where it
// counts through the sanitizer's hook instead of replacing malloc).
#include "allocation_counter.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cstdlib>
#include <memory>
#include <vector>

using sotvsa::test::allocations_during;

namespace {
// Keeps the optimiser from removing an allocation whose result is unused.
void* volatile g_sink = nullptr;
}  // namespace

TEST(AllocationCounter, SeesMallocCallocAndRealloc) {
  EXPECT_EQ(allocations_during([] {
              void* p = std::malloc(24);
              g_sink = p;
              p = std::realloc(p, 4096);
              g_sink = p;
              std::free(p);
              g_sink = std::calloc(3, 8);
              std::free(g_sink);
            }),
            3);
}

TEST(AllocationCounter, SeesOperatorNewAndAlignedNew) {
  struct alignas(64) Wide {
    double x[8];
  };
  EXPECT_EQ(allocations_during([] {
              auto a = std::make_unique<std::vector<double>>(10);  // the vector and its buffer
              auto b = std::make_unique<Wide>();
              g_sink = a.get();
              g_sink = b.get();
            }),
            3);
}

TEST(AllocationCounter, SeesEigensOwnAllocations) {
  EXPECT_EQ(allocations_during([] {
              Eigen::VectorXd v = Eigen::VectorXd::Zero(100);
              g_sink = v.data();
            }),
            1);
}

TEST(AllocationCounter, CountsNothingWhenNothingIsAllocated) {
  std::vector<double> buffer(100);
  EXPECT_EQ(allocations_during([&] {
              for (double& x : buffer) x += 1.0;
            }),
            0);
}
