// Scheduler and introspection: run(n), sink order, real-time pacing and its statistics,
// the background run with between-ticks changes, Graphviz export, profiling.
#include "test_entities.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <chrono>
#include <thread>
#include <utility>
#include <vector>

using namespace sotvsa;
using namespace sotvsa::test;
using testing::HasSubstr;

namespace {
// A run paced at dt seconds of wall time.
const RunOptions kPaced = [] {  // (not designated: g++ 12 warns of the unnamed std::function)
  RunOptions o;
  o.realtime = true;
  return o;
}();

// Records, at each tick, the value of its input (preallocated: no allocation in the tick).
class Recorder final : public Entity {
public:
  Recorder(Graph& g, std::string name) : Entity(g, std::move(name), "Recorder", "records u per tick") {
    set_stateful();
    seen.assign(100000, -1.0);
  }
  void sample(Tick t) override {
    if (t < static_cast<Tick>(seen.size())) seen[static_cast<std::size_t>(t)] = u(t);
  }
  std::vector<double> seen;
  Input<double>& u = add_input<double>("u", "recorded");
};

// A time-dependent source whose compute throws at tick `at` (an entity's run-time check).
class ThrowsAt final : public Entity {
public:
  ThrowsAt(Graph& g, std::string name) : Entity(g, std::move(name), "ThrowsAt", "throws at tick `at`") {
    out.depends_on({});
    out.set_time_dependent(true);
  }
  Tick at = -1;
  Output<double>& out = add_output<double>("out", "t", [this](double& y, Tick t) {
    if (t == at) throw Error("boom at tick " + std::to_string(t), path_of_out());
    y = static_cast<double>(t);
  });

private:
  std::string path_of_out() const { return name() + ".out"; }
};
}  // namespace

TEST(Scheduler, BackgroundRunWhoseTickThrowsStopsAndKeepsTheError) {
  Graph g;
  auto& bad = g.add<ThrowsAt>("bad");
  bad.at = 5;
  g.add_sink(bad.out);
  g.start(100, {});  // before the fix: std::terminate from the runner thread
  while (g.running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(g.now(), 5);
  EXPECT_THAT(g.last_run_error(), HasSubstr("boom at tick 5"));
  bad.at = -1;
  g.run(3);  // the graph is still usable
  EXPECT_EQ(g.now(), 8);
  g.start(2, {});
  g.stop();
  EXPECT_EQ(g.last_run_error(), "");  // a new run starts with no error
}

TEST(Scheduler, ForegroundRunWhoseTickThrowsPropagatesTheError) {
  Graph g(1e-4);
  auto& bad = g.add<ThrowsAt>("bad");
  bad.at = 3;
  g.add_sink(bad.out);
  EXPECT_THROW(g.run(10, kPaced), Error);
  EXPECT_EQ(g.now(), 3);
  EXPECT_FALSE(g.realtime_run());  // not left in real-time mode (tracers would drop rows)
}

TEST(Scheduler, RunAdvancesNowByN) {
  Graph g;
  auto& src = ticking_source(g);
  EXPECT_EQ(g.now(), 0);
  const RunStats st = g.run(25);
  EXPECT_EQ(g.now(), 25);
  EXPECT_EQ(st.ticks, 25);
  g.run(5);
  EXPECT_EQ(g.now(), 30);
  EXPECT_EQ(src.computes, 30);
  EXPECT_EQ(src.out.computed_tick(), 29);
}

// The tick hooks bracket every tick, of a run and of step(), with its tick number; the
// `after` hook runs also when the tick throws; unset, nothing is called.
TEST(Scheduler, TickHooksBracketEveryTickEvenOneThatThrows) {
  struct Log {
    std::vector<std::pair<char, Tick>> calls;
    int computes_seen = 0;
    TickSource* src = nullptr;
  } log;
  Graph g;
  auto& src = g.add<TickSource>("src");
  auto& bad = g.add<ThrowsAt>("bad");
  log.src = &src;
  bad.at = 4;
  g.add_sink(src.out);
  g.add_sink(bad.out);
  log.calls.reserve(32);
  Graph::TickHooks hooks;
  hooks.context = &log;
  hooks.before = [](void* c, Tick t) noexcept {
    auto& l = *static_cast<Log*>(c);
    l.calls.emplace_back('b', t);
    l.computes_seen = l.src->computes;  // before: this tick's computes have not run
  };
  hooks.after = [](void* c, Tick t) noexcept {
    auto& l = *static_cast<Log*>(c);
    l.calls.emplace_back('a', t);
    EXPECT_EQ(l.src->computes, l.computes_seen + 1) << "after tick " << t;
  };
  g.set_tick_hooks(hooks);
  g.run(2);
  g.step();
  EXPECT_THROW(g.run(5), Error);  // tick 4 throws
  EXPECT_EQ(g.now(), 4);          // and does not count as run
  const std::vector<std::pair<char, Tick>> expected = {{'b', 0}, {'a', 0}, {'b', 1}, {'a', 1}, {'b', 2}, {'a', 2},
                                                       {'b', 3}, {'a', 3}, {'b', 4}, {'a', 4}};
  EXPECT_EQ(log.calls, expected);
  g.set_tick_hooks({});
  bad.at = -1;
  g.step();
  EXPECT_EQ(log.calls.size(), expected.size());
}

TEST(Scheduler, StepIsOneTick) {
  Graph g;
  auto& src = ticking_source(g);
  g.step();
  g.step();
  EXPECT_EQ(g.now(), 2);
  EXPECT_EQ(src.computes, 2);
}

TEST(Scheduler, SinksAreEvaluatedInRegistrationOrder) {
  Graph g;
  auto& src = g.add<TickSource>("src");
  int counter = 0;
  Scale* s[3];
  for (int i = 0; i < 3; ++i) {
    s[i] = &g.add<Scale>("s" + std::to_string(i));
    s[i]->order_counter = &counter;
    g.plug(src.out, s[i]->u);
  }
  // registered in the order 2, 0, 1 (not creation order)
  g.add_sink(s[2]->out);
  g.add_sink(s[0]->out);
  g.add_sink(s[1]->out);
  g.add_sink(s[2]->out);  // a second registration is ignored
  EXPECT_EQ(g.sinks().size(), 3u);
  g.run(1);
  EXPECT_EQ(s[2]->order, 1);
  EXPECT_EQ(s[0]->order, 2);
  EXPECT_EQ(s[1]->order, 3);
  g.run(1);
  EXPECT_EQ(s[2]->order, 4);
  EXPECT_EQ(s[0]->order, 5);
  EXPECT_EQ(s[1]->order, 6);
}

TEST(Scheduler, RemovedSinkIsNoLongerEvaluated) {
  Graph g;
  auto& src = ticking_source(g);
  g.run(3);
  g.remove_sink(src.out);
  g.run(3);
  EXPECT_EQ(src.computes, 3);
}

TEST(Scheduler, StatefulEntitySamplesTheTickItWasRunAt) {
  Graph g;
  auto& src = g.add<TickSource>("src");
  auto& rec = g.add<Recorder>("rec");
  g.plug(src.out, rec.u);
  g.run(50);
  for (Tick t = 0; t < 50; ++t) EXPECT_EQ(rec.seen[static_cast<std::size_t>(t)], static_cast<double>(t));
  EXPECT_EQ(rec.seen[50], -1.0);
}

TEST(Scheduler, FastRunMeasuresComputeTimeButNotJitter) {
  Graph g;
  ticking_source(g);
  const RunStats st = g.run(1000);
  EXPECT_FALSE(st.realtime);
  EXPECT_EQ(st.compute.count, 1000u);
  EXPECT_EQ(st.jitter.count, 0u);
  EXPECT_EQ(st.deadline_misses, 0u);
  EXPECT_THAT(st.summary(), HasSubstr("1000 ticks"));
}

TEST(Scheduler, RealTimeRunTakesAboutTheRightWallTimeAndReportsJitter) {
  // 2000 ticks at 1 kHz: about 2 s of wall time. Loose bounds: this checks pacing, not
  // speed, on a shared machine.
  Graph g(1e-3);
  ticking_source(g);
  const auto t0 = std::chrono::steady_clock::now();
  const RunStats st = g.run(2000, kPaced);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GT(wall, 1.5);
  EXPECT_LT(wall, 4.0);
  EXPECT_GT(st.wall_s, 1.5);
  EXPECT_LT(st.wall_s, 4.0);
  EXPECT_TRUE(st.realtime);
  EXPECT_EQ(st.ticks, 2000);
  EXPECT_EQ(st.jitter.count, 2000u);
  EXPECT_GE(st.jitter.max_us, st.jitter.mean());
  EXPECT_GE(st.jitter.percentile(99), 0.0);
  EXPECT_LE(st.deadline_misses, 2000u);
  EXPECT_THAT(st.summary(), HasSubstr("jitter mean"));
  EXPECT_THAT(st.summary(), HasSubstr("deadline misses"));
  std::printf("real-time run: %s\n", st.summary().c_str());
}

TEST(Scheduler, RealTimeRunCountsDeadlineMisses) {
  // Each tick computes for 3 ms at a 1 ms period: every tick ends late, by at least two
  // periods past its deadline, so each misses at least three deadlines (its own and
  // those of the two ticks that could not start), and its own compute overran.
  Graph g(1e-3);
  auto& src = g.add<TickSource>("src");
  auto& slow = g.add<Scale>("slow");
  slow.spin_us = 3000;
  g.plug(src.out, slow.u);
  g.add_sink(slow.out);
  const RunStats st = g.run(20, kPaced);
  EXPECT_EQ(st.late_ticks, 20u);
  EXPECT_EQ(st.compute_overruns, 20u);
  EXPECT_GE(st.deadline_misses, 60u);  // more on a loaded machine, never fewer
}

TEST(Scheduler, AStallCountsEveryDeadlineItMissed) {
  // One tick of fifty stalls 30.5 ms at a 1 ms period: its own deadline (1 ms after its
  // start) and the 29 that fall before it ends are missed (the old count said 1), and the stall is
  // the worst tick, at the graph tick where it happened (a 30 ms preemption of another
  // tick would be needed to take its place).
  Graph g(1e-3);
  auto [src, stall] = clocked_scale(g, "stall");
  g.add_sink(stall.out);
  RunOptions opt = kPaced;
  opt.progress_every = 1;
  // The spin is set between ticks: on for tick 20 only.
  opt.progress = [&](Tick done, Tick) { stall.spin_us = done == 20 ? 30500.0 : 0.0; };
  const Tick start = g.now();
  const RunStats st = g.run(50, opt);
  EXPECT_GE(st.deadline_misses, 30u);
  EXPECT_GE(st.late_ticks, 1u);
  EXPECT_GE(st.compute_overruns, 1u);
  EXPECT_EQ(st.worst_tick, start + 20);
  EXPECT_GE(st.compute.max_us, 30500.0);
  // The stall is in the histogram at its size (1 % bins above 1 ms), not clipped.
  EXPECT_GE(st.compute.percentile(100), 30500.0);
  EXPECT_EQ(st.compute.overflow, 0u);
}

TEST(Scheduler, LatencyHistogramMeasuresLongTicksToOnePercent) {
  LatencyHistogram h;
  for (int i = 0; i < 99; ++i) h.add(10.0);
  h.add(12345.0);  // one 12.3 ms tick
  EXPECT_NEAR(h.percentile(100), 12345.0, 1e-9);  // the max bounds the last bin
  LatencyHistogram g;
  for (int i = 0; i < 100; ++i) g.add(2000.0 + 100.0 * i);  // 2 .. 11.9 ms
  EXPECT_NEAR(g.percentile(50), 6900.0, 0.01 * 6900.0);
  EXPECT_NEAR(g.percentile(99), 11800.0, 0.01 * 11800.0);
  for (int i = 0; i < LatencyHistogram::kBins; ++i)
    EXPECT_LT(LatencyHistogram::lower_edge(i), LatencyHistogram::lower_edge(i + 1)) << i;
  EXPECT_GT(LatencyHistogram::lower_edge(LatencyHistogram::kBins), 1e7);  // 10 s
  EXPECT_NEAR(LatencyHistogram::lower_edge(LatencyHistogram::kFineBins), 1000.0, 1e-12);  // continuous at 1 ms
}

TEST(Scheduler, APercentileInTheOverflowIsNotReportedAsAValue) {
  LatencyHistogram h;
  h.add(1.0);
  h.add(2e7);  // 20 s: beyond the histogram
  h.add(3e7);
  EXPECT_EQ(h.overflow, 2u);
  EXPECT_TRUE(std::isinf(h.percentile(99)));  // not the max, not a bin edge
  EXPECT_NEAR(h.percentile(33), 1.0, 0.11);
  RunStats st;
  st.compute = h;
  EXPECT_THAT(st.summary(), HasSubstr("p99 > 10 s"));
}

TEST(Scheduler, LatencyHistogramPercentiles) {
  LatencyHistogram h;
  for (int i = 1; i <= 100; ++i) h.add(i);  // 1 .. 100 us
  EXPECT_EQ(h.count, 100u);
  EXPECT_DOUBLE_EQ(h.mean(), 50.5);
  EXPECT_NEAR(h.percentile(50), 50.0, 0.11);
  EXPECT_NEAR(h.percentile(99), 99.0, 0.11);
  EXPECT_EQ(h.max_us, 100.0);
  h.add(5000);
  EXPECT_EQ(h.overflow, 0u);  // 5 ms is binned (1 % wide bins from 1 ms to 10 s)
}

TEST(Scheduler, BackgroundRunAppliesAChangeBetweenTicks) {
  Graph g(1e-4);
  auto& s = constant_scale(g, "s", 1.0);
  auto& rec = g.add<Recorder>("rec");
  g.plug(s.out, rec.u);
  g.start(10000, kPaced);  // 10 kHz for 1 s: long enough to change something mid-run
  EXPECT_TRUE(g.running());
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  Tick changed_at = -1;
  g.between_ticks([&] {
    changed_at = g.now();
    s.set_parameter("gain", 2.0);
  });
  EXPECT_GT(changed_at, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  g.stop();
  EXPECT_FALSE(g.running());
  const Tick end = g.now();
  ASSERT_GT(end, changed_at);
  ASSERT_LT(end, 10000);  // stop() ended the run early
  // every tick before the change saw the old gain, every tick from it the new one
  for (Tick t = 0; t < end; ++t)
    ASSERT_EQ(rec.seen[static_cast<std::size_t>(t)], t < changed_at ? 1.0 : 2.0) << "t = " << t;
  EXPECT_EQ(g.last_run_stats().ticks, end);
}

TEST(Scheduler, StopFromBetweenTicksEndsTheRun) {
  // A shell command run between ticks may stop the run: it must not join its own thread.
  Graph g(1e-4);
  ticking_source(g);
  g.start(100000, kPaced);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  g.between_ticks([&] { g.stop(); });
  for (int i = 0; i < 2000 && g.running(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_FALSE(g.running());
  EXPECT_LT(g.now(), 100000);
  g.stop();  // joins the finished thread
}

TEST(Scheduler, BetweenTicksRunsAtOnceWhenNotRunning) {
  Graph g;
  bool ran = false;
  g.between_ticks([&] { ran = true; });
  EXPECT_TRUE(ran);
}

TEST(Scheduler, BetweenTicksPassesErrorsBackToTheCaller) {
  Graph g(1e-4);
  ticking_source(g);
  g.start(5000, kPaced);
  EXPECT_THROW(g.between_ticks([&] { g.entity("nope"); }), Error);
  EXPECT_TRUE(g.running());  // the run goes on
  g.stop();
}

TEST(Scheduler, BackgroundRunThatEndsByItselfLeavesTheGraphUsable) {
  Graph g;
  ticking_source(g);
  g.start(100, {});
  while (g.running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(g.now(), 100);
  g.run(10);  // a foreground run after a finished background one
  EXPECT_EQ(g.now(), 110);
}

TEST(Scheduler, StartingTwiceIsRefused) {
  Graph g(1e-3);
  ticking_source(g);
  g.start(1000, kPaced);
  EXPECT_THROW(g.start(10, kPaced), Error);
  EXPECT_THROW(g.run(10), Error);
  g.stop();
}

TEST(Scheduler, ProgressIsReportedEveryNTicks) {
  Graph g;
  ticking_source(g);
  std::vector<Tick> calls;
  RunOptions opt;
  opt.progress_every = 25;
  opt.progress = [&](Tick done, Tick total) {
    calls.push_back(done);
    EXPECT_EQ(total, 100);
  };
  g.run(100, opt);
  EXPECT_THAT(calls, testing::ElementsAre(25, 50, 75, 100));
}

TEST(Introspection, GraphvizExportHoldsEntitiesPlugsAndDependencies) {
  Graph g;
  auto& src = g.add<TickSource>("src");
  auto& a = g.add<Add>("a");
  g.plug(src.out, a.a);
  a.b.set_constant(1.0);
  g.add_sink(a.out);
  const std::string dot = g.to_dot();
  EXPECT_THAT(dot, HasSubstr("digraph"));
  EXPECT_THAT(dot, HasSubstr("cluster_src"));
  EXPECT_THAT(dot, HasSubstr("label=\"a : Add\""));
  EXPECT_THAT(dot, HasSubstr("\"src.out\" -> \"a.a\";"));                      // the plug
  EXPECT_THAT(dot, HasSubstr("\"a.a\" -> \"a.out\" [style=dashed"));           // a dependency
  EXPECT_THAT(dot, HasSubstr("\"a.b\" -> \"a.out\" [style=dashed"));
  EXPECT_THAT(dot, HasSubstr("\"const a.b\" -> \"a.b\""));                     // the constant
  EXPECT_THAT(dot, testing::Not(HasSubstr("\"src.out\" -> \"a.b\"")));
}

TEST(Introspection, ProfilingAttributesExclusiveTimeToEachEntity) {
  // up spins 5 ms per compute and feeds down, which spins 0.2 ms: down's time must not
  // include up's (exclusive time), and each is charged for its own computes. The spins
  // are wall time, so a preemption inside one inflates it: the gap is wide for that.
  Graph g;
  auto& src = g.add<TickSource>("src");
  auto& up = g.add<Scale>("up");
  auto& down = g.add<Scale>("down");
  up.spin_us = 5000;
  down.spin_us = 200;
  g.plug(src.out, up.u);
  g.plug(up.out, down.u);
  g.add_sink(down.out);
  g.set_profiling(true);
  g.run(10);
  g.set_profiling(false);
  EXPECT_EQ(up.profile_computes(), 10);
  EXPECT_EQ(down.profile_computes(), 10);
  EXPECT_GE(up.profile_ns(), 10 * 5'000'000);
  EXPECT_GE(down.profile_ns(), 10 * 200'000);
  EXPECT_LT(down.profile_ns(), up.profile_ns() / 2);  // inclusive time would exceed up's
  const std::string report = g.profile_report();
  EXPECT_THAT(report, HasSubstr("up"));
  EXPECT_LT(report.find("up "), report.find("down "));  // sorted by time, largest first
  g.reset_profile();
  EXPECT_EQ(up.profile_ns(), 0);
}

namespace {
// A stateful entity whose sample() and commit() each spin for a while (the work a
// simulator step or a tracer does outside any output's compute).
class SlowState final : public Entity {
public:
  SlowState(Graph& g, std::string name) : Entity(g, std::move(name), "SlowState", "spins in sample and commit") {
    set_stateful();
  }
  static void spin(double us) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::nanoseconds(static_cast<long>(us * 1e3));
    while (std::chrono::steady_clock::now() < until) {
    }
  }
  void sample(Tick t) override {
    u(t);  // reads its source: that compute is charged to the source, not here
    spin(300);
  }
  void commit(Tick) override { spin(200); }
  Input<double>& u = add_input<double>("u", "read in sample");
};
}  // namespace

TEST(Introspection, ProfilingChargesSampleAndCommitToTheirEntity) {
  Graph g;
  auto& src = g.add<TickSource>("src");
  auto& up = g.add<Scale>("up");
  // 3 ms per compute against the state's 0.5 ms: a loaded machine's preemption (which
  // lengthens any spin) cannot turn the comparison below around.
  up.spin_us = 3000;
  g.plug(src.out, up.u);
  auto& state = g.add<SlowState>("state");
  g.plug(up.out, state.u);
  g.set_profiling(true);
  g.run(10);
  g.set_profiling(false);
  EXPECT_EQ(state.profile_state_calls(), 20);  // a sample and a commit per tick
  EXPECT_EQ(state.profile_computes(), 0);
  EXPECT_GE(state.profile_ns(), 10 * 500'000);
  EXPECT_LT(state.profile_ns(), up.profile_ns());  // up's 3 ms computes are not charged to state
  EXPECT_EQ(up.profile_computes(), 10);
  EXPECT_THAT(g.profile_report(), HasSubstr("sample/commit"));
}

TEST(Introspection, ProfilingOffChargesNothing) {
  Graph g;
  auto& src = ticking_source(g);
  g.run(10);
  EXPECT_EQ(src.profile_computes(), 0);
}
