// The real-time rule end to end: the two-stage controller on the humanoid, assembled by
// the shipped script (scripts/wholebody/balance.lua: robot dynamics, task features, the
// SOT torque solver at 1 kHz, optionally the compliance solver at 200 Hz, the 30-joint
// MPC bank, the VSA array and the whole-body simulator at 10 kHz) allocates nothing on
// the ticking thread once warm. The script runs its own scenario through the in-process
// Lua shell; the graph it leaves is then stepped under the allocation counter.
#include "allocation_counter.hpp"

#include <sotvsa/kernel/graph.hpp>

#include "lua_shell.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace {

struct Counted {
  long allocations;
  std::int64_t sot_solves;
  bool robot_diverged;
};

Counted balance_then_count(const std::vector<std::string>& extra_args) {
  sotvsa::Graph graph;
  sotvsa::LuaShell shell(graph);
  std::vector<std::string> args{::testing::TempDir() + "wholebody_allocation", "0.5", "40"};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  EXPECT_TRUE(shell.run_file("scripts/wholebody/balance.lua", args)) << "the script failed (its error is above)";
  const auto solves = [&] { return std::get<std::int64_t>(graph.signal("sot.solve").value_at(graph.now() - 1)); };
  const std::int64_t solves_before = solves();
  Counted c{};
  // 2000 ticks = 0.2 s: 200 whole-body solves, 40 compliance solves, 2000 MPC ticks.
  c.allocations = sotvsa::test::allocations_during([&] {
    for (int i = 0; i < 2000; ++i) graph.step();
  });
  c.sot_solves = solves() - solves_before;
  c.robot_diverged = std::get<bool>(graph.signal("robot.diverged").value_at(graph.now() - 1));
  return c;
}

TEST(WholeBodyGraph, TheBalanceControllerTicksWithoutAllocating) {
  const Counted c = balance_then_count({});
  EXPECT_EQ(c.allocations, 0) << "heap allocations in 2000 ticks (rerun with SOTVSA_TRACE_ALLOCATIONS=1)";
  EXPECT_EQ(c.sot_solves, 200);  // the whole-body stage did run, at 1 kHz
  EXPECT_FALSE(c.robot_diverged);
}

TEST(WholeBodyGraph, WithTheComplianceStageTooItTicksWithoutAllocating) {
  const Counted c = balance_then_count({"compliance"});
  EXPECT_EQ(c.allocations, 0) << "heap allocations in 2000 ticks (rerun with SOTVSA_TRACE_ALLOCATIONS=1)";
  EXPECT_EQ(c.sot_solves, 200);
  EXPECT_FALSE(c.robot_diverged);
}

}  // namespace
