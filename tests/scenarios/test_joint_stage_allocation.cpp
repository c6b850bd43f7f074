// The real-time rule for a whole joint stage: once warm, a tick of 30 VSA joints (MPC +
// simulator each) and a tracer allocates nothing on the ticking thread.
#include "allocation_counter.hpp"
#include "joint_stage_bank.hpp"

#include <gtest/gtest.h>


TEST(JointStageGraph, ThirtyJointsTickWithoutAllocating) {
  sotvsa::Graph graph;
  sotvsa::test::build_joint_stage(graph, 30, ::testing::TempDir() + "joint_stage_alloc.csv");
  graph.run(200);  // warm-up: first solves, tracer ring
  sotvsa::test::AllocationCounter allocations;
  for (int i = 0; i < 2000; ++i) graph.step();  // through pulse edges (every 20 ms)
  EXPECT_EQ(allocations.count(), 0) << "heap allocations during 2000 ticks of a 30-joint stage";
}
