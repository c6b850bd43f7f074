// A paced run's steady state takes no page fault and allocates nothing (issue 14): the
// two-stage controller on the humanoid as scripts/wholebody/balance.lua builds it (with
// the compliance stage: dynamics, tasks, the SOT at 1 kHz, compliance at 200 Hz, in their
// rate groups; the 30-joint MPC bank, the VSAs and the whole-body simulator at 10 kHz),
// run paced in real time (RunOptions{realtime = true}: the scheduler sleeps to each
// deadline, measures jitter, counts misses; the slow groups on their own threads) after
// the script's own run. Counted from the ticking thread (the 10 kHz group),
// between two calls of the run's progress callback (which the scheduler makes on that
// thread, between ticks): the heap allocations (tests/support/allocation_counter.hpp) and
// the minor and major page faults (getrusage: RUSAGE_THREAD, and RUSAGE_SELF for every
// thread of the process), after a warm-up within
// the same run. A fault in the tick is a page first touched there: on a live robot a
// stall of microseconds to milliseconds (issue 14 measured 0.8-2 ms spikes) that
// mlockall does not prevent for memory mapped later, so the stages preallocate and
// write through what they fill.
//
// Counts, never time: the machine may be loaded and the run miss deadlines; the counts
// do not depend on it.
#include "allocation_counter.hpp"

#include <sotvsa/kernel/graph.hpp>

#include "lua_shell.hpp"

#include <gtest/gtest.h>

#include <sys/mman.h>
#include <sys/resource.h>

#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <variant>

namespace {

struct Faults {
  long minor = 0, major = 0;
};

Faults faults(int who) {
  rusage usage{};
  getrusage(who, &usage);
  return {usage.ru_minflt, usage.ru_majflt};
}

template <class T>
T read(sotvsa::Graph& graph, const std::string& signal) {
  return std::get<T>(graph.signal(signal).value_at(graph.now() - 1));
}

// Otherwise the test below proves nothing: pages first touched on this thread are
// counted as its faults.
TEST(WholeBodyPacedRun, TheFaultCountSeesPagesFirstTouched) {
  constexpr std::size_t kPages = 64, kPage = 4096;
  void* p = mmap(nullptr, kPages * kPage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(p, MAP_FAILED);
  const Faults before = faults(RUSAGE_THREAD);
  for (std::size_t i = 0; i < kPages; ++i) static_cast<volatile char*>(p)[i * kPage] = 1;
  const Faults after = faults(RUSAGE_THREAD);
  munmap(p, kPages * kPage);
  EXPECT_GE(after.minor + after.major - before.minor - before.major, static_cast<long>(kPages) / 2)
      << "(transparent huge pages may serve several pages per fault, not all 64 in one)";
}

TEST(WholeBodyPacedRun, TheSteadyStateTakesNoPageFaultAndAllocatesNothing) {
  std::filesystem::current_path(SOTVSA_SOURCE_DIR);
  sotvsa::Graph graph;
  sotvsa::LuaShell shell(graph);
  const std::string out = ::testing::TempDir() + "wholebody_paced_faults";
  ASSERT_TRUE(shell.run_file("scripts/wholebody/balance.lua", {out, "0.5", "40", "compliance"}))
      << "scripts/wholebody/balance.lua failed (its error is above)";
  ASSERT_NE(graph.find("compliance"), nullptr);
  const std::int64_t sot_before = read<std::int64_t>(graph, "sot.solve");

  // 1 s of simulated time paced at 10 kHz: 0.3 s of warm-up inside the paced run (the
  // scheduler's own first sleeps and statistics), then 0.7 s counted (about 1 s of wall
  // time here; longer on a loaded machine, where the compute overruns the period).
  constexpr sotvsa::Tick kWarmUp = 3000, kTicks = 10000, kEvery = 1000;
  struct Window {
    std::optional<sotvsa::test::AllocationCounter> counter;
    Faults thread_before{}, thread_after{}, process_before{}, process_after{};
    long allocations = -1;
    sotvsa::Tick first_faulting_window = -1;  // the first kEvery ticks (counted) with a fault
    Faults last{};
  } w;
  sotvsa::RunOptions options;
  options.realtime = true;
  // As a live run is configured (live.lua): the process's memory locked. Without it the
  // kernel may reclaim or migrate a resident page at any time, and the next touch of it
  // faults, at a random tick (1 fault in ~40 % of the runs here); the run goes on if the
  // process may not lock (it says so).
  options.lock_memory = true;
  options.progress_every = kEvery;
  options.progress = [&w](sotvsa::Tick done, sotvsa::Tick total) {
    const Faults now = faults(RUSAGE_THREAD);
    if (done == kWarmUp) {
      w.thread_before = now;
      w.process_before = faults(RUSAGE_SELF);
      w.counter.emplace();
    } else if (done > kWarmUp && now.minor + now.major > w.last.minor + w.last.major && w.first_faulting_window < 0) {
      w.first_faulting_window = done - kEvery;
    }
    w.last = now;
    if (done == total) {
      w.allocations = w.counter->count();
      w.thread_after = now;
      w.process_after = faults(RUSAGE_SELF);
    }
  };
  const Faults at_start = faults(RUSAGE_THREAD);
  const sotvsa::RunStats stats = graph.run(kTicks, options);
  ASSERT_EQ(stats.ticks, kTicks);
  const long minor = w.thread_after.minor - w.thread_before.minor, major = w.thread_after.major - w.thread_before.major;
  std::printf("[measured] paced run of %ld ticks (%.2f s wall, %lu deadline misses, compute max %.0f us): in the "
              "last %ld ticks, %ld allocations, %ld minor and %ld major page faults on the ticking thread (the "
              "process: %ld minor, %ld major); in the warm-up (its first %ld ticks, the run's start included) %ld "
              "minor, %ld major\n",
              static_cast<long>(stats.ticks), stats.wall_s, static_cast<unsigned long>(stats.deadline_misses),
              stats.compute.max_us, static_cast<long>(kTicks - kWarmUp), w.allocations, minor, major,
              w.process_after.minor - w.process_before.minor, w.process_after.major - w.process_before.major,
              static_cast<long>(kWarmUp), w.thread_before.minor - at_start.minor, w.thread_before.major - at_start.major);
  EXPECT_TRUE(stats.realtime);
  EXPECT_EQ(w.allocations, 0) << "heap allocations in the paced steady state (rerun with SOTVSA_TRACE_ALLOCATIONS=1)";
  EXPECT_EQ(minor, 0) << "minor page faults in the paced steady state, first in the ticks from "
                      << w.first_faulting_window << " of the run: memory first touched in the tick";
  EXPECT_EQ(major, 0) << "major page faults in the paced steady state";
  // The process too: the slow groups' threads (balance runs on hrp2.rate_groups; paced,
  // each group on its own thread) take none either.
  EXPECT_EQ(w.process_after.minor - w.process_before.minor, 0) << "minor page faults of the process";
  EXPECT_EQ(w.process_after.major - w.process_before.major, 0) << "major page faults of the process";
  // The controller did run: whole-body solves (at 1 kHz, fewer if a loaded machine made
  // the group overrun), no fault, standing.
  const std::int64_t solves = read<std::int64_t>(graph, "sot.solve") - sot_before;
  for (const sotvsa::GroupStats& g : stats.groups)
    std::printf("[measured] group %s: %lu ticks, %lu overruns, %lu skipped\n", g.name.c_str(),
                static_cast<unsigned long>(g.ticks), static_cast<unsigned long>(g.overruns),
                static_cast<unsigned long>(g.skipped));
  EXPECT_GT(solves, 0);
  EXPECT_LE(solves, kTicks / 10);
  EXPECT_FALSE(read<bool>(graph, "sot.fault"));
  EXPECT_FALSE(read<bool>(graph, "compliance.fault"));
  EXPECT_FALSE(read<bool>(graph, "robot.diverged"));
}

}  // namespace
