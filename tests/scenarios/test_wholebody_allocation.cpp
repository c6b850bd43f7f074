// The real-time rule end to end: the two-stage controller on the humanoid, assembled by
// the shipped script (scripts/wholebody/balance.lua: robot dynamics, task features, the
// SOT torque solver at 1 kHz, optionally the compliance solver at 200 Hz, the 30-joint
// MPC bank, the VSA array and the whole-body simulator at 10 kHz) allocates nothing on
// the ticking thread once warm, and takes no page fault. The script runs its own scenario
// through the in-process Lua shell; the graph it leaves is then stepped under the
// allocation counter. And the
// whole jump (scripts/wholebody/jump.lua on the VSAs with the landing compliance: crouch,
// thrust, contacts released, flight, touchdown, contacts and the compliance stage back,
// each switched inside a tick by the script's Sequencer) is counted tick by tick through
// the graph's tick hooks, while the script runs it.
#include "allocation_counter.hpp"
#include "realtime_memory.hpp"

#include <sotvsa/kernel/graph.hpp>

#include "lua_shell.hpp"

#include <gtest/gtest.h>

#include <sys/resource.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace {

struct Counted {
  long allocations = -1, minor_faults = -1;
  std::int64_t sot_solves = 0, compliance_solves = 0;
  bool sot_fault = true, compliance_fault = false, robot_diverged = true;
};

// Minor page faults of the calling thread so far (the tick's: the tracer writes on its own).
long minor_faults_of_this_thread() {
  rusage usage{};
  getrusage(RUSAGE_THREAD, &usage);
  return usage.ru_minflt;
}

template <class T>
T read(sotvsa::Graph& graph, const std::string& signal) {
  return std::get<T>(graph.signal(signal).value_at(graph.now() - 1));
}

Counted balance_then_count(const std::vector<std::string>& extra_args) {
  // The script reads its helpers and models by paths relative to the source tree.
  std::filesystem::current_path(SOTVSA_SOURCE_DIR);
  const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string out = ::testing::TempDir() + "wholebody_allocation_" + test->name();
  sotvsa::Graph graph;
  sotvsa::LuaShell shell(graph);
  std::vector<std::string> args{out, "0.5", "40"};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  Counted c;
  if (!shell.run_file("scripts/wholebody/balance.lua", args)) {
    ADD_FAILURE() << "scripts/wholebody/balance.lua failed (its error is above)";
    return c;
  }
  // One tick first: the script's last reads at now() ran that tick's solves already.
  graph.step();
  const bool with_compliance = graph.find("compliance") != nullptr;
  const std::int64_t sot_before = read<std::int64_t>(graph, "sot.solve");
  const std::int64_t compliance_before = with_compliance ? read<std::int64_t>(graph, "compliance.solves") : 0;
  // 2000 ticks = 0.2 s: 200 whole-body solves, 40 compliance solves, 2000 MPC ticks.
  sotvsa::test::map_like_a_realtime_run();
  const long faults_before = minor_faults_of_this_thread();
  c.allocations = sotvsa::test::allocations_during([&] {
    for (int i = 0; i < 2000; ++i) graph.step();
  });
  c.minor_faults = minor_faults_of_this_thread() - faults_before;
  c.sot_solves = read<std::int64_t>(graph, "sot.solve") - sot_before;
  c.sot_fault = read<bool>(graph, "sot.fault");
  if (with_compliance) {
    c.compliance_solves = read<std::int64_t>(graph, "compliance.solves") - compliance_before;
    c.compliance_fault = read<bool>(graph, "compliance.fault");
  }
  c.robot_diverged = read<bool>(graph, "robot.diverged");
  return c;
}

TEST(WholeBodyGraph, TheBalanceControllerTicksWithoutAllocating) {
  const Counted c = balance_then_count({});
  EXPECT_EQ(c.allocations, 0) << "heap allocations in 2000 ticks (rerun with SOTVSA_TRACE_ALLOCATIONS=1)";
  EXPECT_EQ(c.minor_faults, 0) << "minor page faults in 2000 ticks: something fills memory it did not touch first";
  EXPECT_EQ(c.sot_solves, 200);  // the whole-body stage did run, at 1 kHz, and did not fail
  EXPECT_FALSE(c.sot_fault);
  EXPECT_FALSE(c.robot_diverged);
}

TEST(WholeBodyGraph, WithTheComplianceStageTooItTicksWithoutAllocating) {
  const Counted c = balance_then_count({"compliance"});
  EXPECT_EQ(c.allocations, 0) << "heap allocations in 2000 ticks (rerun with SOTVSA_TRACE_ALLOCATIONS=1)";
  EXPECT_EQ(c.minor_faults, 0) << "minor page faults in 2000 ticks: something fills memory it did not touch first";
  EXPECT_EQ(c.sot_solves, 200);
  EXPECT_FALSE(c.sot_fault);
  EXPECT_EQ(c.compliance_solves, 40);  // at 200 Hz, and it did not fail
  EXPECT_FALSE(c.compliance_fault);
  EXPECT_FALSE(c.robot_diverged);
}

// Every tick of the jump is counted, except the first ticks after the script creates
// entities (their outputs are sized by their first computes): the Sequencer's
// transitions (the contact and task switches, the CoM segments set from the touchdown
// state, the compliance stage's stiffnesses plugged into the MPCs at take-off and
// unplugged at the end) run inside counted ticks. So that no work escapes the count, the whole-body solves that ran inside the
// counted ticks are counted too (a script reading a signal at now() would run the next
// tick's solve between ticks, outside the hooks).
struct TickAllocations {
  static constexpr sotvsa::Tick kWarmUpTicks = 100;  // 10 ms after the last entity created
  sotvsa::Graph* graph = nullptr;
  std::size_t entities = 0;
  sotvsa::Tick created_at = 0;
  int warm_ups = 0;
  const sotvsa::Output<std::int64_t>* sot_solve = nullptr;  // once the script made it
  std::int64_t solves_before = 0, solves_in_counted_ticks = 0, solves_when_counting_began = -1;
  std::optional<sotvsa::test::AllocationCounter> counter;
  long allocations = 0, counted_ticks = 0;
  sotvsa::Tick first_allocating_tick = -1;
  long faults_before = 0, minor_faults = 0;
  sotvsa::Tick first_faulting_tick = -1;

  static void before(void* self, sotvsa::Tick t) noexcept {
    auto& c = *static_cast<TickAllocations*>(self);
    if (c.graph->entity_count() != c.entities) {
      c.entities = c.graph->entity_count();
      c.created_at = t;
      ++c.warm_ups;
      if (sotvsa::Entity* sot = c.graph->find("sot"))
        if (sotvsa::SignalBase* solve = sot->find_signal("solve"))
          c.sot_solve = static_cast<const sotvsa::Output<std::int64_t>*>(solve);
    }
    if (t - c.created_at < kWarmUpTicks) return;
    if (t - c.created_at == kWarmUpTicks) {  // the plugins are loaded by now
      sotvsa::test::map_like_a_realtime_run();
    }
    if (c.sot_solve) {
      c.solves_before = c.sot_solve->cached();
      if (c.solves_when_counting_began < 0) c.solves_when_counting_began = c.solves_before;
    }
    c.faults_before = minor_faults_of_this_thread();
    c.counter.emplace();
  }
  static void after(void* self, sotvsa::Tick t) noexcept {
    auto& c = *static_cast<TickAllocations*>(self);
    if (!c.counter) return;
    const long n = c.counter->count();
    c.counter.reset();
    const long faults = minor_faults_of_this_thread() - c.faults_before;
    c.minor_faults += faults;
    if (faults > 0 && c.first_faulting_tick < 0) c.first_faulting_tick = t;
    c.allocations += n;
    ++c.counted_ticks;
    if (n > 0 && c.first_allocating_tick < 0) c.first_allocating_tick = t;
    if (c.sot_solve) c.solves_in_counted_ticks += c.sot_solve->cached() - c.solves_before;
  }
};

TEST(WholeBodyGraph, TheJumpOnVsasWithLandingComplianceAllocatesInNoTickAfterItsWarmUp) {
  std::filesystem::current_path(SOTVSA_SOURCE_DIR);
  sotvsa::Graph graph;
  sotvsa::LuaShell shell(graph);
  TickAllocations count;
  count.graph = &graph;
  graph.set_tick_hooks({&TickAllocations::before, &TickAllocations::after, &count});
  const std::string out = ::testing::TempDir() + "wholebody_allocation_jump";
  ASSERT_TRUE(shell.run_file("scripts/wholebody/jump.lua", {out, "actuators=vsa", "compliance"}))
      << "the jump failed (its error is above)";
  graph.set_tick_hooks({});
  ASSERT_NE(count.sot_solve, nullptr);
  const std::int64_t solves = count.sot_solve->cached() - count.solves_when_counting_began;
  std::printf("[measured] %ld heap allocations in %ld counted ticks of the jump (first at tick %ld); %ld of the %ld "
              "whole-body solves since counting began ran inside counted ticks; %d warm-ups\n",
              count.allocations, count.counted_ticks, static_cast<long>(count.first_allocating_tick),
              static_cast<long>(count.solves_in_counted_ticks), static_cast<long>(solves), count.warm_ups);
  EXPECT_EQ(count.allocations, 0) << "first at tick " << count.first_allocating_tick
                                  << " (rerun with SOTVSA_TRACE_ALLOCATIONS=1)";
  // Nor does a tick fill memory page by page: the TorqueMetrics' records are written
  // through when sized (before, each of their 6 buffers faulted a page in every 512
  // samples on each of the 30 joints: 8372 faults over these ticks). The code, the
  // read-only data and the stack are brought in when counting begins, as mlockall and the
  // kernel's stack prefault do for a paced run (docs/realtime.md, "Page faults"; with the
  // executable pages alone, 1 fault was left at one tick of the thrust).
  std::printf("[measured] %ld minor page faults in the counted ticks (first at tick %ld)\n", count.minor_faults,
              static_cast<long>(count.first_faulting_tick));
  EXPECT_EQ(count.minor_faults, 0) << "first at tick " << count.first_faulting_tick;
  // The script creates its entities twice (the settling stage, then the two stages): only
  // those two warm-ups are exempt. The jump (stand, crouch, thrust, flight, landing,
  // stand: > 3 s at 1 kHz) ran its solves inside counted ticks.
  EXPECT_EQ(count.warm_ups, 2);
  EXPECT_GT(solves, 3000);
  EXPECT_EQ(count.solves_in_counted_ticks, solves);
}

}  // namespace
