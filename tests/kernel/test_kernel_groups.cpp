// Rate groups: a slow group's tick k, computed from what its boundaries received at k, is
// seen by the base group from k + latency on; inline, threaded and paced runs give the
// same values bit for bit; a late group never stalls the base group and is counted.
#include "allocation_counter.hpp"
#include "test_entities.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <thread>
#include <vector>

using namespace sotvsa;
using namespace sotvsa::test;
using ::testing::HasSubstr;

namespace {

// A damped double integrator, the plant: (x, v) next from (x, v, u) now.
class Plant final : public Entity {
public:
  Plant(Graph& g, std::string name) : Entity(g, std::move(name), "Plant", "x'' = u - 0.3 x'") {
    set_stateful();
    x.depends_on({});
    x.set_time_dependent(true);
  }
  Input<double>& u = add_input<double>("u", "force");
  Output<double>& x = add_output<double>("x", "position", [this](double& y, Tick) { y = x_; });
  void sample(Tick t) override {
    const double f = u(t);
    nx_ = x_ + 1e-3 * v_;
    nv_ = v_ + 1e-3 * (f - 0.3 * v_);
  }
  void commit(Tick) override {
    x_ = nx_;
    v_ = nv_;
  }

private:
  double x_ = 0.3, v_ = 0.0, nx_ = 0.0, nv_ = 0.0;
};

// A nonlinear controller (so that any reordering of the arithmetic would show).
class Controller final : public Entity {
public:
  Controller(Graph& g, std::string name) : Entity(g, std::move(name), "Controller", "u = -k sin(x - ref)") {}
  Input<double>& x = add_input<double>("x", "position");
  Output<double>& u = add_output<double>("u", "force", [this](double& y, Tick t) {
    ++computes;
    y = -40.0 * std::sin(x(t) - 1.0) + 0.01 * std::cos(3.0 * static_cast<double>(t) * 1e-3);
  });
  int computes = 0;
};

// out = u, sleeping `sleep_ms` in its compute at tick `sleep_at` (a stalled solver).
class Sleeper final : public Entity {
public:
  Sleeper(Graph& g, std::string name) : Entity(g, std::move(name), "Sleeper", "out = u, slow once") {}
  Tick sleep_at = -1;
  int sleep_ms = 0;
  Input<double>& u = add_input<double>("u", "in");
  Output<double>& out = add_output<double>("out", "u", [this](double& y, Tick t) {
    if (t == sleep_at) std::this_thread::sleep_for(std::chrono::milliseconds(sleep_ms));
    y = u(t);
  });
};

// out = u, throwing at tick `throw_at` (an entity's own check).
class Thrower final : public Entity {
public:
  Thrower(Graph& g, std::string name) : Entity(g, std::move(name), "Thrower", "out = u, throws once") {}
  Tick throw_at = -1;
  Input<double>& u = add_input<double>("u", "in");
  Output<double>& out = add_output<double>("out", "u", [this](double& y, Tick t) {
    if (t == throw_at) throw Error("the solver failed", name() + ".out", "check its inputs");
    y = u(t);
  });
};

// Records a base-group signal every tick (what the joint stage would see).
class Recorder final : public Entity {
public:
  Recorder(Graph& g, std::string name) : Entity(g, std::move(name), "Recorder", "keeps u per tick") {
    set_stateful();
    values.reserve(100000);
  }
  Input<double>& u = add_input<double>("u", "recorded");
  void sample(Tick t) override { values.push_back(u(t)); }
  std::vector<double> values;
};

// The closed loop: plant (base) -> boundary -> controller (group "slow") -> boundary -> plant.
struct Loop {
  explicit Loop(Tick period, Tick latency, double dt = 1e-4) : g(dt) {
    slow = &g.add_group("slow", {.period = period, .latency = latency});
    plant = &g.add<Plant>("plant");
    ctrl = &g.add<Controller>("ctrl");
    rec = &g.add<Recorder>("rec");
    g.assign(*ctrl, *slow);
    g.add_boundary(plant->x, ctrl->x);
    back = &g.add_boundary(ctrl->u, plant->u);
    g.plug(back->output(), rec->u);
  }
  Graph g;
  RateGroup* slow;
  Plant* plant;
  Controller* ctrl;
  Recorder* rec;
  BoundaryBase* back;
};

// A base-group entity that, at the commit of its planned ticks, posts work setting a slow
// group's Scale gain (what a Sequencer does to the whole-body stage at a phase change).
class GainPoster final : public Entity {
public:
  GainPoster(Graph& g, std::string name, RateGroup& group, Scale& target)
      : Entity(g, std::move(name), "GainPoster", "posts gain changes to a slow group"), group_(group) {
    set_stateful();
    work.target = &target;
  }
  struct SetGain final : PostedWork {
    Scale* target = nullptr;
    double gain = 0.0;
    bool refuse = false;
    std::vector<Tick> applied;  // the ticks it was applied at
    void apply(Tick k) override {
      if (refuse) throw Error("the gain was refused", "poster", "post another");
      target->gain = gain;
      applied.push_back(k);
    }
  };
  std::vector<std::pair<Tick, double>> plan;  // (tick, gain)
  std::vector<bool> queued;                   // what post() returned, in order
  SetGain work;
  void sample(Tick) override {}
  void commit(Tick t) override {
    for (const auto& [at, gain] : plan)
      if (at == t) {
        work.gain = gain;
        queued.push_back(graph().post(group_, work));
      }
  }

private:
  RateGroup& group_;
};

// The smallest graph across rate groups: the base group's clock "src" -> boundary -> a
// Stage `name` in the group "slow" -> boundary `back` -> the base group's recorder "rec".
template <class Stage>
struct ThroughTheSlowGroup {
  ThroughTheSlowGroup(Graph& g, const GroupOptions& options, const std::string& name)
      : slow(g.add_group("slow", options)),
        src(g.add<TickSource>("src")),
        stage(g.add<Stage>(name)),
        rec(g.add<Recorder>("rec")) {
    g.assign(stage, slow);
    g.add_boundary(src.out, stage.u);
    back = &g.add_boundary(stage.out, rec.u);
  }
  RateGroup& slow;
  TickSource& src;
  Stage& stage;
  Recorder& rec;
  BoundaryBase* back;
};

// src (base) -> twice (group "slow", period 10, latency 4, gain 2) -> rec (base), with a
// poster in the base group.
struct Posting {
  explicit Posting(double dt = 1e-4) : g(dt) {
    twice->gain = 2.0;
    poster = &g.add<GainPoster>("poster", *slow, *twice);
  }
  Graph g;
  ThroughTheSlowGroup<Scale> chain{g, {.period = 10, .latency = 4}, "twice"};
  RateGroup* slow = &chain.slow;
  Scale* twice = &chain.stage;
  Recorder* rec = &chain.rec;
  GainPoster* poster;
};

RunOptions threads(bool on) {
  RunOptions o;
  o.group_threads = on ? RunOptions::GroupThreads::threads : RunOptions::GroupThreads::inline_;
  return o;
}

}  // namespace

TEST(Groups, ASlowResultIsSeenFromItsTickPlusLatencyAndHeldUntilTheNext) {
  for (bool threaded : {false, true}) {
    Graph g;
    auto [slow, src, twice, rec, b] = ThroughTheSlowGroup<Scale>(g, {.period = 10, .latency = 4}, "twice");
    twice.gain = 2.0;
    g.add_sink(b->output());
    g.run(200, threads(threaded));
    ASSERT_EQ(rec.values.size(), 200u);
    for (Tick t = 0; t < 200; ++t) {
      // the slow tick k = the last multiple of 10 at or before t - 4; before the first
      // result (t < 4) the boundary holds its writer's value when the run was prepared
      const Tick k = t < 4 ? 0 : (t - 4) / 10 * 10;
      ASSERT_EQ(rec.values[static_cast<std::size_t>(t)], 2.0 * static_cast<double>(k))
          << "tick " << t << (threaded ? " threaded" : " inline");
    }
    // once per slow tick 0, 10, ..., 190: priming computed tick 0 before the run
    EXPECT_EQ(twice.computes, 20);
  }
}

TEST(Groups, RunStatisticsCountEachGroupsTicks) {
  Loop loop(10, 10);
  const RunStats s = loop.g.run(1000, threads(true));
  ASSERT_EQ(s.groups.size(), 1u);
  EXPECT_EQ(s.groups[0].name, "slow");
  EXPECT_TRUE(s.groups[0].threaded);
  // ticks 0, 10, ..., 990 dispatched; the last result (990) is due at 1000, next run
  EXPECT_EQ(s.groups[0].ticks, 99u);
  EXPECT_EQ(s.groups[0].compute.count, 99u);
  EXPECT_EQ(s.groups[0].overruns, 0u);
  EXPECT_TRUE(s.reproducible);
}

TEST(Groups, InlineAndThreadedRunsAreBitIdenticalAndSplitRunsEqualOneRun) {
  Loop a(10, 10), b(10, 10), c(10, 7);
  a.g.run(3000, threads(false));
  b.g.run(1000, threads(true));
  b.g.run(1, threads(false));  // a run may end anywhere, also between a tick and its result
  b.g.run(1999, threads(true));
  ASSERT_EQ(a.rec->values.size(), 3000u);
  ASSERT_EQ(b.rec->values.size(), 3000u);
  for (std::size_t i = 0; i < 3000; ++i) ASSERT_EQ(a.rec->values[i], b.rec->values[i]) << "tick " << i;
  // The loop is not trivial: the controller moves the plant, and the latency matters.
  c.g.run(3000, threads(false));
  EXPECT_NE(a.rec->values[2999], c.rec->values[2999]);
  EXPECT_GT(std::abs(a.rec->values[2999] - a.rec->values[0]), 1.0);
}

TEST(Groups, APacedRunWithoutOverrunEqualsTheFastRun) {
  Loop fast(5, 5, 1e-3), paced(5, 5, 1e-3);
  fast.g.run(400, threads(false));
  RunOptions o;
  o.realtime = true;
  const RunStats s = paced.g.run(400, o);
  ASSERT_EQ(s.groups.size(), 1u);
  EXPECT_TRUE(s.groups[0].threaded);
  if (!s.reproducible)
    GTEST_SKIP() << "the machine delayed the slow thread past its 5 ms latency (" << s.groups[0].overruns
                 << " overruns): no equality to check; " << s.summary();
  ASSERT_EQ(paced.rec->values.size(), 400u);
  for (std::size_t i = 0; i < 400; ++i) ASSERT_EQ(fast.rec->values[i], paced.rec->values[i]) << "tick " << i;
}

// 1 kHz base; the slow group (period 5) stalls 40 ms at its tick 100; paced.
struct LateGroup {
  explicit LateGroup(int max_overruns = 0)
      : g(1e-3), chain(g, {.period = 5, .latency = 5, .max_overruns = max_overruns}, "sleeper") {
    chain.stage.sleep_at = 100;
    chain.stage.sleep_ms = 40;
  }
  RunStats run() {
    RunOptions o;
    o.realtime = true;
    return g.run(300, o);
  }
  Graph g;
  ThroughTheSlowGroup<Sleeper> chain;
  Recorder* rec = &chain.rec;
  BoundaryBase* back = chain.back;
};

// The ticks of the stall, from what the run recorded: the result of tick 100 is due at
// 105, while the group sleeps; the stall lasts from there to the first tick whose value
// differs from what the base group got at 105. (An earlier result may be late too on a
// loaded machine: that one is not the stall.)
struct Stall {
  Tick first = 105, back = 105;
};
Stall stall_in(const std::vector<double>& v) {
  Stall s;
  const double seen = v[static_cast<std::size_t>(s.first)];
  while (s.back < static_cast<Tick>(v.size()) && v[static_cast<std::size_t>(s.back)] == seen) ++s.back;
  return s;
}

// What is asserted holds on a loaded machine too (other results may be late as well, the
// base thread itself may be descheduled and skip ahead): the stall is 40 ms against a 5 ms
// latency; the ticks it covers are read from the run, no figure of time is asserted.
TEST(Groups, ALateGroupLeavesTheBaseGroupOnTimeHoldsItsValueAndIsCounted) {
  LateGroup late;
  const RunStats s = late.run();
  ASSERT_EQ(s.groups.size(), 1u);
  const GroupStats& gs = s.groups[0];
  EXPECT_FALSE(s.reproducible);
  // The base group never waited for it and ran every tick.
  EXPECT_EQ(gs.waits, 0u);
  EXPECT_EQ(s.ticks, 300);
  // The result of tick 100 was late (or one before it, on a loaded machine), and the ticks
  // it blocked were skipped.
  EXPECT_GE(gs.overruns, 1u);
  EXPECT_LE(gs.first_overrun_tick, 105);
  EXPECT_GE(gs.skipped, 1u);
  EXPECT_GE(gs.last_overrun_tick, gs.first_overrun_tick);
  // The stall is in its compute (a 40 ms sleep against a 5 ms latency): counted as late by
  // its own compute, which other overruns on a loaded machine need not be.
  EXPECT_GE(gs.compute_overruns, 1u);
  EXPECT_LE(gs.compute_overruns, gs.overruns);
  // While it slept the base saw one value, the last result it had: an earlier tick's,
  // whole (the source's value at a multiple of 5), never a newer, torn or zero one; then
  // the late result and those after it.
  const auto& v = late.rec->values;
  ASSERT_EQ(v.size(), 300u);
  const Stall st = stall_in(v);
  const double held = v[static_cast<std::size_t>(st.first)];
  EXPECT_LE(held, 95.0);
  EXPECT_EQ(std::fmod(held, 5.0), 0.0);
  EXPECT_GT(st.back, st.first + 5) << "held for more than a period";
  ASSERT_LT(st.back, 300);
  EXPECT_GT(v[static_cast<std::size_t>(st.back)], held);
  EXPECT_EQ(std::fmod(v[static_cast<std::size_t>(st.back)], 5.0), 0.0);
  EXPECT_GT(v.back(), 140.0);
}

TEST(Groups, AfterMaxOverrunsInARowTheBaseGroupGetsTheSafeValue) {
  LateGroup late(1);
  late.back->set_safe(Value(-7.0));
  const RunStats s = late.run();
  EXPECT_GE(s.groups[0].safe_mode_entries, 1u);
  const auto& v = late.rec->values;
  ASSERT_EQ(v.size(), 300u);
  // safe from the first late result (max_overruns 1) until a result is on time again
  const Stall st = stall_in(v);
  EXPECT_EQ(v[static_cast<std::size_t>(st.first)], -7.0);
  EXPECT_GT(st.back, st.first + 5);
  // on time again: back to the results (a whole source value, not the safe one)
  bool back = false;
  for (Tick t = st.back; t < 300; ++t) back = back || v[static_cast<std::size_t>(t)] >= 100.0;
  EXPECT_TRUE(back);
}

TEST(Groups, InSafeModeTheBaseGroupGetsTheFallbackSignalAndItsResultsAfter) {
  LateGroup late(1);
  late.back->set_safe(Value(-7.0));  // a fallback signal takes precedence over the value
  auto& pd = late.g.add<TickSource>("pd");
  pd.scale = -1.0;
  late.g.plug(pd.out, late.back->fallback());
  const RunStats s = late.run();
  EXPECT_GE(s.groups[0].safe_mode_entries, 1u);
  const auto& v = late.rec->values;
  ASSERT_EQ(v.size(), 300u);
  // the fallback's own value at each tick of safe mode, not a held one
  const Tick first = 105;  // the result of 100 is late (max_overruns 1: safe at once)
  Tick t = first;
  for (; t < 300 && v[static_cast<std::size_t>(t)] < 0.0; ++t)
    EXPECT_EQ(v[static_cast<std::size_t>(t)], -static_cast<double>(t)) << "tick " << t;
  EXPECT_GT(t, first + 5) << "in safe mode for more than a period";
  bool back = false;
  for (; t < 300; ++t) back = back || v[static_cast<std::size_t>(t)] >= 100.0;
  EXPECT_TRUE(back) << "on time again: back to the results";
}

TEST(Groups, AFallbackMustBeOfTheReadingGroup) {
  Graph g;
  auto [slow, src, twice, rec, to_base] = ThroughTheSlowGroup<Scale>(g, {.period = 10}, "twice");
  twice.gain = 2.0;
  auto& other = g.add<TickSource>("other");
  g.assign(other, slow);
  BoundaryBase& back = *to_base;
  EXPECT_THAT(error_of([&] { g.plug(other.out, back.fallback()); }),
              HasSubstr("(rate group 'slow') into " + back.name() + ".fallback (rate group 'base')"));
  EXPECT_EQ(&g.group_of(back.fallback()), &g.base_group());
  EXPECT_NO_THROW(g.plug(src.out, back.fallback()));
  EXPECT_NO_THROW(g.run(30));
  EXPECT_EQ(rec.values[25], 2 * 10.0) << "not in safe mode: the group's result";
}

TEST(Groups, PluggingAcrossGroupsWithoutABoundaryIsRefused) {
  Graph g;
  auto& slow = g.add_group("slow", {.period = 10});
  auto& src = g.add<TickSource>("src");
  auto& s = g.add<Scale>("s");
  g.assign(s, slow);
  try {
    g.plug(src.out, s.u);
    FAIL() << "plugged across groups";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot plug src.out (rate group 'base') into s.u (rate group 'slow')"));
    EXPECT_THAT(e.what(), HasSubstr("boundary(src.out, s.u)"));
  }
  // and moving an entity whose plugs would then cross is refused, leaving it where it was
  auto& t = g.add<Scale>("t");
  g.plug(src.out, t.u);
  EXPECT_THROW(g.assign(t, slow), Error);
  EXPECT_EQ(&t.group(), &g.base_group());
}

TEST(Groups, AnAlgebraicLoopThroughABoundaryIsLegalLikeAUnitDelay) {
  // sum(t) = t + 0.5 sum(t - 1): the half computed in the slow group, seen one tick late.
  Graph g;
  auto& slow = g.add_group("slow", {.period = 1, .latency = 1});
  auto& src = g.add<TickSource>("src");
  auto& sum = g.add<Add>("sum");
  auto& half = g.add<Scale>("half");
  auto& rec = g.add<Recorder>("rec");
  half.gain = 0.5;
  g.assign(half, slow);
  g.plug(src.out, sum.a);
  g.plug(sum.out, rec.u);
  g.add_boundary(sum.out, half.u);
  auto& back = g.add_boundary(half.out, sum.b);
  // Its value before the first result cannot come from its writer (which reads it).
  try {
    g.run(1, threads(false));
    FAIL() << "primed an algebraic loop";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("needs its own value to start"));
  }
  back.set_initial(Value(0.0));
  g.run(10, threads(false));
  double expect = 0.0;
  ASSERT_EQ(rec.values.size(), 10u);
  for (Tick t = 0; t < 10; ++t) {
    expect = static_cast<double>(t) + 0.5 * (t == 0 ? 0.0 : expect);
    EXPECT_EQ(rec.values[static_cast<std::size_t>(t)], expect) << "tick " << t;
  }
}

TEST(Groups, AnErrorInAGroupsTickNamesTheGroupAndEndsTheRun) {
  for (bool threaded : {false, true}) {
    Graph g;
    auto [slow, src, bad, rec, back] = ThroughTheSlowGroup<Thrower>(g, {.period = 10}, "bad");
    bad.throw_at = 50;
    try {
      g.run(100, threads(threaded));
      FAIL() << "no error";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr("the solver failed (in rate group 'slow', its tick 50)"));
      EXPECT_THAT(e.what(), HasSubstr("at tick 60"));
    }
    // the graph stays usable: the next run goes on from there
    bad.throw_at = -1;
    EXPECT_NO_THROW(g.run(20, threads(threaded)));
  }
}

TEST(Groups, WorkPostedAtTickTAppliesAtTheGroupsNextTickInEveryKindOfRun) {
  // posted at the commit of 23: the group's tick 30 is the first to compute with gain 3,
  // and the base sees it from 34 on
  auto expected = [](Tick t) {
    const Tick k = t < 4 ? 0 : (t - 4) / 10 * 10;
    return (k >= 30 ? 3.0 : 2.0) * static_cast<double>(k);
  };
  for (int kind = 0; kind < 3; ++kind) {  // inline, threaded, paced
    Posting p(1e-3);
    p.poster->plan = {{23, 3.0}};
    RunOptions o = threads(kind == 1);
    o.realtime = kind == 2;
    const RunStats s = p.g.run(100, o);
    if (kind == 2 && !s.reproducible) {
      std::printf("the paced run was late (loaded machine): not compared; %s\n", s.summary().c_str());
      continue;
    }
    EXPECT_EQ(p.poster->work.applied, std::vector<Tick>{30}) << "run kind " << kind;
    ASSERT_EQ(p.rec->values.size(), 100u);
    for (Tick t = 0; t < 100; ++t)
      ASSERT_EQ(p.rec->values[static_cast<std::size_t>(t)], expected(t)) << "tick " << t << ", run kind " << kind;
  }
}

TEST(Groups, WorkPostedAtAGroupsOwnTickWaitsForItsNextTick) {
  // posted at the commit of 30 (after the group's tick 30 was dispatched): tick 40
  Posting p;
  p.poster->plan = {{30, 3.0}};
  p.g.run(60, threads(true));
  EXPECT_EQ(p.poster->work.applied, std::vector<Tick>{40});
  EXPECT_EQ(p.rec->values[43], 2.0 * 30);
  EXPECT_EQ(p.rec->values[44], 3.0 * 40);
}

TEST(Groups, PendingWorkPostedAgainKeepsItsPlaceAndAppliesOnceWithItsLatestState) {
  Posting p;
  p.poster->plan = {{21, 3.0}, {25, 5.0}};
  p.g.run(50, threads(false));
  EXPECT_EQ(p.poster->queued, (std::vector<bool>{true, false}));
  EXPECT_EQ(p.poster->work.applied, std::vector<Tick>{30});
  EXPECT_EQ(p.twice->gain, 5.0);
}

TEST(Groups, PendingWorkCrossesTheEndOfARunAndIsWithdrawnWhenDestroyed) {
  Posting p;
  p.poster->plan = {{23, 3.0}};
  p.g.run(25, threads(true));  // ends at 24: posted, not applied
  EXPECT_TRUE(p.poster->work.pending());
  p.g.run(10, threads(true));  // ticks 25..34: the group's tick 30 takes it
  EXPECT_EQ(p.poster->work.applied, std::vector<Tick>{30});
  EXPECT_FALSE(p.poster->work.pending());
  {
    GainPoster::SetGain gone;
    gone.target = p.twice;
    gone.gain = 7.0;
    EXPECT_TRUE(p.g.post(*p.slow, gone));
  }  // destroyed while pending: withdrawn
  p.g.run(20, threads(true));
  EXPECT_EQ(p.twice->gain, 3.0);
}

TEST(Groups, AnErrorInPostedWorkEndsTheRunAndTheGraphGoesOn) {
  for (bool threaded : {false, true}) {
    Posting p;
    p.poster->plan = {{23, 3.0}};
    p.poster->work.refuse = true;
    try {
      p.g.run(100, threads(threaded));
      FAIL() << "no error";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr("the gain was refused"));
    }
    EXPECT_FALSE(p.poster->work.pending()) << "the refused work is not retried";
    EXPECT_EQ(p.twice->gain, 2.0);
    EXPECT_NO_THROW(p.g.run(20, threads(threaded)));
  }
}

TEST(Groups, AssigningAppliesThePendingWorkFirstAndTheBaseGroupTakesNoPost) {
  Posting p;
  p.poster->plan = {{3, 3.0}};
  p.g.run(5, threads(false));
  ASSERT_TRUE(p.poster->work.pending());
  auto& other = p.g.add_group("other", {.period = 5});
  p.g.assign_with_boundaries({p.twice}, other);
  EXPECT_FALSE(p.poster->work.pending());
  EXPECT_EQ(p.twice->gain, 3.0);
  GainPoster::SetGain w;
  w.target = p.twice;
  try {
    p.g.post(p.g.base_group(), w);
    FAIL() << "posted to the base group";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("not to the base group"));
  }
}

TEST(Groups, GroupAndLatencyOptionsAreChecked) {
  Graph g;
  EXPECT_THROW(g.add_group("a", {.period = 0}), Error);
  EXPECT_THROW(g.add_group("a", {.period = 10, .latency = 11}), Error);
  g.add_group("a", {.period = 10});
  EXPECT_EQ(g.group("a").latency(), 10) << "latency 0 means a period";
  EXPECT_THROW(g.add_group("a", {.period = 5}), Error);
  try {
    g.group("b");
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("base, a"));
  }
}

TEST(Groups, ASteadyStateTickWithGroupsAllocatesNothing) {
  // Inline, the groups' ticks run inside the base tick, so the count covers them.
  Loop loop(10, 10);
  loop.g.run(100, threads(false));  // warm-up: the partition, the boundaries' buffers
  EXPECT_EQ(allocations_during([&] {
              for (int i = 0; i < 1000; ++i) loop.g.step();
            }),
            0);
  EXPECT_EQ(loop.rec->values.size(), 1100u);
}

TEST(Groups, GraphvizShowsTheGroupsAsClustersAndTheBoundaries) {
  Loop loop(10, 10);
  const std::string dot = loop.g.to_dot();
  EXPECT_THAT(dot, HasSubstr("subgraph \"cluster_group_slow\""));
  EXPECT_THAT(dot, HasSubstr("label=\"group slow (every 10 ticks, latency 10)\""));
  EXPECT_THAT(dot, HasSubstr("label=\"ctrl_u_to_base : Boundary\";\n    style=filled"));
  // the controller is drawn inside its group's cluster, the plant outside it
  const auto group_at = dot.find("cluster_group_slow"), group_end = dot.find("\n  }\n", group_at);
  const auto ctrl_at = dot.find("cluster_ctrl\""), plant_at = dot.find("cluster_plant\"");
  EXPECT_TRUE(ctrl_at > group_at && ctrl_at < group_end);
  EXPECT_TRUE(plant_at < group_at || plant_at > group_end);
}
