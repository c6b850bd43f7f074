// Laziness and memoisation: when a signal recomputes and when a read costs only a check.
#include "test_entities.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <string>

using namespace sotvsa;
using namespace sotvsa::test;

TEST(Laziness, PureSignalWithUnchangedInputComputesOnceOverManyTicks) {
  Graph g;
  auto& s = g.add<Scale>("s");
  s.gain = 3.0;
  s.u.set_constant(2.0);
  for (Tick t = 0; t < 100; ++t) EXPECT_EQ(s.out(t), 6.0);
  EXPECT_EQ(s.computes, 1);
}

TEST(Laziness, PureSignalRecomputesWhenItsUpstreamSerialAdvances) {
  Graph g;
  auto [src, s] = clocked_scale(g, "s");
  for (Tick t = 0; t < 10; ++t) EXPECT_EQ(s.out(t), static_cast<double>(t));
  EXPECT_EQ(src.computes, 10);
  EXPECT_EQ(s.computes, 10);
}

TEST(Laziness, PureSignalDownstreamOfAnUnchangedPureSignalDoesNotRecompute) {
  Graph g;
  auto& a = constant_scale(g, "a", 1.0);
  auto& b = fed_scale(g, "b", a.out);
  const auto serial0 = (b.out(0), b.out.serial());
  for (Tick t = 1; t < 50; ++t) b.out(t);
  EXPECT_EQ(a.computes, 1);
  EXPECT_EQ(b.computes, 1);
  EXPECT_EQ(b.out.serial(), serial0);
}

TEST(Laziness, SecondReadAtTheSameTickDoesNotRecompute) {
  Graph g;
  auto [src, s] = clocked_scale(g, "s");
  s.out(7);
  const auto serial = s.out.serial();
  s.out(7);
  src.out(7);
  EXPECT_EQ(src.computes, 1);
  EXPECT_EQ(s.computes, 1);
  EXPECT_EQ(s.out.serial(), serial);
}

TEST(Laziness, TimeDependentSignalRecomputesAtEachNewTick) {
  Graph g;
  auto& src = g.add<TickSource>("src");
  src.scale = 0.5;
  for (Tick t = 0; t < 10; ++t) EXPECT_EQ(src.out(t), 0.5 * static_cast<double>(t));
  EXPECT_EQ(src.computes, 10);
}

TEST(Laziness, SerialsAreUniqueAcrossSignalsOfAGraph) {
  Graph g;
  auto& a = g.add<TickSource>("a");
  auto& b = g.add<TickSource>("b");
  a.out(0);
  b.out(0);
  EXPECT_NE(a.out.serial(), b.out.serial());
  const auto before = a.out.serial();
  a.out(1);
  EXPECT_GT(a.out.serial(), before);
}

// The lattice (add_lattice) on a time-dependent source: layer 0 sums the source with itself.
struct Lattice {
  static constexpr int kLayers = 20;
  Graph g;
  TickSource* src = &g.add<TickSource>("src");
  std::vector<std::array<Add*, 2>> node = add_lattice(g, src->out, src->out, kLayers);
};

TEST(Laziness, DiamondLatticeEvaluatesEachNodeOncePerTick) {
  Lattice lat;
  Add& top = *lat.node[Lattice::kLayers - 1][0];
  for (Tick t = 0; t < 5; ++t) {
    // each node of layer l is 2^(l+1) t: the value proves every path was summed
    EXPECT_EQ(top.out(t), std::ldexp(static_cast<double>(t), Lattice::kLayers));
    lat.node[Lattice::kLayers - 1][1]->out(t);  // the other top node shares the whole lattice
  }
  EXPECT_EQ(lat.src->computes, 5);
  for (const auto& layer : lat.node)
    for (Add* n : layer) EXPECT_EQ(n->computes, 5) << n->name();
}

TEST(Laziness, UnchangedLatticeCostsNoComputeOnANewTick) {
  Graph g;
  auto& c = g.add<Scale>("c");  // a pure source: constant input
  c.u.set_constant(1.0);
  Add& top = *add_lattice(g, c.out, c.out, 20).back()[0];
  EXPECT_EQ(top.out(0), std::ldexp(1.0, 20));
  for (Tick t = 1; t < 100; ++t) top.out(t);
  EXPECT_EQ(top.computes, 1);
  EXPECT_EQ(c.computes, 1);
}

// Every change the kernel is told of, between two reads at the same tick, recomputes the
// changed entity's output and what reads it downstream. A scale of 2 feeds a reader
// (gain 1); the change is made, both are read again at tick 3.
struct SameTickChange {
  const char* name;
  void (*apply)(Graph& g, Scale& s);
  double expected;  // both outputs after the change
};
void PrintTo(const SameTickChange& change, std::ostream* os) { *os << change.name; }

class AChangeAtTheSameTick : public ::testing::TestWithParam<SameTickChange> {};

TEST_P(AChangeAtTheSameTick, RecomputesTheEntityAndItsReader) {
  Graph g;
  auto& s = constant_scale(g, "s", 2.0);
  auto& reader = fed_scale(g, "reader", s.out);
  EXPECT_EQ(reader.out(3), 2.0);
  GetParam().apply(g, s);
  EXPECT_EQ(s.out(3), GetParam().expected);
  EXPECT_EQ(reader.out(3), GetParam().expected);
  EXPECT_EQ(s.computes, 2);
  EXPECT_EQ(reader.computes, 2);
}

INSTANTIATE_TEST_SUITE_P(
    Laziness, AChangeAtTheSameTick,
    ::testing::Values(
        SameTickChange{"SettingAParameter", [](Graph&, Scale& s) { s.set_parameter("gain", 5.0); }, 10.0},
        SameTickChange{"SettingAConstant", [](Graph& g, Scale& s) { g.set_constant(s.u, Value(7.0)); }, 7.0},
        // Serials count computations, not value changes: the kernel never compares values.
        SameTickChange{"SettingAConstantToTheSameValue", [](Graph&, Scale& s) { s.u.set_constant(2.0); }, 2.0},
        SameTickChange{"Invalidating", [](Graph&, Scale& s) { s.out.invalidate(); }, 2.0}),
    [](const ::testing::TestParamInfo<SameTickChange>& change) { return std::string(change.param.name); });

TEST(Laziness, IntConstantConvertsToADoubleInput) {
  Graph g;
  auto& s = g.add<Scale>("s");
  g.set_constant(s.u, Value(std::int64_t{4}));
  EXPECT_EQ(s.out(0), 4.0);
}

TEST(Laziness, RereadingAfterRewiringSeesTheNewSource) {
  Graph g;
  auto& a = g.add<Scale>("a");
  auto& b = g.add<Scale>("b");
  auto& s = g.add<Scale>("s");
  a.u.set_constant(1.0);
  b.u.set_constant(2.0);
  g.plug(a.out, s.u);
  EXPECT_EQ(s.out(0), 1.0);
  g.plug(b.out, s.u);
  EXPECT_EQ(s.out(0), 2.0);
}

TEST(Graphs, TwoGraphsSideBySideAreIndependent) {
  Graph g1(1e-3), g2(1e-4);
  auto& a = g1.add<TickSource>("src");
  auto& b = g2.add<TickSource>("src");  // same name in another graph: allowed
  a.scale = 1.0;
  b.scale = 2.0;
  g1.add_sink(a.out);
  g1.run(10);
  EXPECT_EQ(g1.now(), 10);
  EXPECT_EQ(g2.now(), 0);
  EXPECT_EQ(b.out(3), 6.0);
  EXPECT_DOUBLE_EQ(g1.time(), 10 * 1e-3);
}

TEST(Graphs, DuplicateEntityNameIsRefusedWithTheExistingClass) {
  Graph g;
  g.add<TickSource>("x");
  try {
    g.add<Scale>("x");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("'x' already exists (TickSource)"));
  }
}

TEST(Graphs, ChangingDtRecomputesTimeDependentSignalsAtTheSameTick) {
  // A generator's value at tick t depends on dt (t * dt seconds); reading it again at
  // the same tick after set_dt must not return the value for the old dt.
  Graph g(1.0);
  auto [src, s] = clocked_scale(g, "s");
  s.out(5);
  const int before = src.computes;
  g.set_dt(0.5);
  s.out(5);
  EXPECT_EQ(src.computes, before + 1);
}

// The "unchanged tick" shortcut: a signal with nothing time-dependent upstream answers
// a new tick in O(1) without visiting its dependencies. These check it never hides a
// change that did not come from time.
namespace {
struct Chain {  // c -> s1 -> s2 -> s3 (pure)
  Graph g;
  Scale& c = g.add<Scale>("c");
  Scale& s1 = g.add<Scale>("s1");
  Scale& s2 = g.add<Scale>("s2");
  Scale& s3 = g.add<Scale>("s3");
  Chain() {
    c.u.set_constant(1.0);
    g.plug(c.out, s1.u);
    g.plug(s1.out, s2.u);
    g.plug(s2.out, s3.u);
    s3.out(0);
    s3.out(1);
  }
};
}  // namespace

TEST(UnchangedTick, ConstantSetAtTheRootIsSeenAtTheLeafOnTheNextTick) {
  Chain ch;
  ch.c.u.set_constant(5.0);
  EXPECT_EQ(ch.s3.out(2), 5.0);
  EXPECT_EQ(ch.s3.computes, 2);
}

TEST(UnchangedTick, ParameterSetAtTheRootIsSeenAtTheLeafOnTheNextTick) {
  Chain ch;
  ch.s1.set_parameter("gain", 3.0);
  EXPECT_EQ(ch.s3.out(2), 3.0);
}

TEST(UnchangedTick, InvalidatingAnUpstreamSignalRecomputesDownstream) {
  Chain ch;
  ch.c.gain = 4.0;  // written behind the kernel's back...
  ch.c.out.invalidate();  // ...and announced
  EXPECT_EQ(ch.s3.out(2), 4.0);
}

TEST(UnchangedTick, MakingAnUpstreamSignalTimeDependentIsFollowed) {
  Chain ch;
  ch.c.out.set_time_dependent(true);
  ch.s3.out(2);
  ch.s3.out(3);
  EXPECT_EQ(ch.c.computes, 3);  // t = 0 (first), 2 (invalidated), 3 (time-dependent)
}

TEST(UnchangedTick, PluggingATimeDependentSourceInMakesTheChainFollowTime) {
  Chain ch;
  auto& src = ch.g.add<TickSource>("src");
  ch.g.plug(src.out, ch.s1.u);
  EXPECT_EQ(ch.s3.out(7), 7.0);
  EXPECT_EQ(ch.s3.out(8), 8.0);
  ch.g.unplug(ch.s1.u);
  ch.s1.u.set_constant(2.0);  // and back to a constant: the chain stops following time
  EXPECT_EQ(ch.s3.out(9), 2.0);
  const int n = ch.s3.computes;
  ch.s3.out(10);
  EXPECT_EQ(ch.s3.computes, n);
  EXPECT_FALSE(ch.s3.out.time_sensitive());
}

TEST(UnchangedTick, RatedSignalUpstreamStillUpdatesAtItsPeriod) {
  Graph g;
  auto& c = constant_scale(g, "c", 1.0);
  auto& leaf = fed_scale(g, "leaf", c.out);
  auto [src, slow] = clocked_scale(g, "slow", 10);
  g.plug(slow.out, leaf.u);
  for (Tick t = 0; t < 30; ++t) ASSERT_EQ(leaf.out(t), static_cast<double>(t - t % 10));
  EXPECT_TRUE(leaf.out.time_sensitive());
}

TEST(UnchangedTick, ErrorInAComputeDoesNotLeaveAStaleValueBehind) {
  // Reading throws once (unplugged); after replugging, the value is computed, not the
  // cache of before the error.
  Graph g;
  auto& a = constant_scale(g, "a", 1.0);
  auto& b = fed_scale(g, "b", a.out);
  EXPECT_EQ(b.out(0), 1.0);
  g.unplug(a.u);
  EXPECT_THROW(b.out(1), Error);
  a.u.set_constant(6.0);
  EXPECT_EQ(b.out(2), 6.0);
}

// The three ways an Output holds its compute (signal.hpp): a small trivially copyable
// callable inline, any other callable in the std::function (called through a pointer to
// it), a ComputeFn given as such (through the virtual compute). Each must compute, keep
// its own state between computes (one copy of the callable, not two) and follow its input.
class ThreeCallables final : public Entity {
public:
  explicit ThreeCallables(Graph& g, std::string name) : Entity(g, std::move(name), "ThreeCallables", "three ways") {}
  Input<double>& u = add_input<double>("u", "input");
  // Inline: captures `this` and a counter by value (mutable): 16 bytes, trivially copyable.
  Output<double>& counted = add_output<double>(
      "counted", "u + the number of computes", [this, n = std::int64_t{0}](double& y, Tick t) mutable {
        ++n;
        y = u(t) + static_cast<double>(n);
      });
  // In the std::function: a captured string is not trivially copyable.
  Output<double>& named = add_output<double>(
      "named", "u * the length of a name", [this, word = std::string("sixteen chars...")](double& y, Tick t) {
        y = u(t) * static_cast<double>(word.size());
      });
  // A ComputeFn: the virtual compute.
  Output<double>& given =
      add_output<double>("given", "2 u", Output<double>::ComputeFn([this](double& y, Tick t) { y = 2.0 * u(t); }));
};

TEST(Outputs, EachWayOfHoldingTheComputeComputesKeepsItsStateAndFollowsItsInput) {
  for (bool plans : {true, false}) {
    Graph g;
    g.set_evaluation_plans(plans);
    auto& src = g.add<TickSource>("src");
    auto& e = g.add<ThreeCallables>("e");
    g.plug(src.out, e.u);
    for (Tick t = 0; t < 5; ++t)
      for (int read = 0; read < 2; ++read) {  // the second read of a tick computes nothing
        EXPECT_EQ(e.counted(t), static_cast<double>(t) + static_cast<double>(t + 1)) << "plans " << plans;
        EXPECT_EQ(e.named(t), 16.0 * static_cast<double>(t)) << "plans " << plans;
        EXPECT_EQ(e.given(t), 2.0 * static_cast<double>(t)) << "plans " << plans;
      }
    EXPECT_EQ(e.counted.has_plan(), plans);
  }
}
