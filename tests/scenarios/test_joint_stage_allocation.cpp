// The real-time rule for a whole joint stage: once warm, a tick of 30 VSA joints (MPC +
// simulator each) and a tracer allocates nothing on the ticking thread.
#include "joint_stage_bank.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
thread_local bool counting = false;
std::atomic<long> allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  if (counting) allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

TEST(JointStageGraph, ThirtyJointsTickWithoutAllocating) {
  sotvsa::Graph graph;
  sotvsa::test::build_joint_stage(graph, 30, ::testing::TempDir() + "joint_stage_alloc.csv");
  graph.run(200);  // warm-up: first solves, tracer ring
  allocations = 0;
  counting = true;
  for (int i = 0; i < 2000; ++i) graph.step();  // through pulse edges (every 20 ms)
  counting = false;
  EXPECT_EQ(allocations.load(), 0) << "heap allocations during 2000 ticks of a 30-joint stage";
}
