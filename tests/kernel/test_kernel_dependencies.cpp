// What an output's check compares: its dependencies' serials against its own (linked
// inline for up to two dependencies, in a second array beyond), and the layout that
// makes a tick touch few cache lines (docs/kernel.md).
//
// Each behaviour is checked with and without evaluation plans (the plan walk and the
// recursion read the same checks), crossing the inline/spilled boundary both ways.
#include "test_entities.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <memory>

using namespace sotvsa;
using namespace sotvsa::test;
using ::testing::HasSubstr;

namespace {

// out = a + 10 b + 100 c, whatever it declares it depends on (so that a test can see
// which inputs trigger a compute); `add_d()` adds a fourth input after construction.
class Weighted final : public Entity {
public:
  Weighted(Graph& g, std::string name) : Entity(g, std::move(name), "Weighted", "a + 10 b + 100 c (+ 1000 d)") {}
  int computes = 0;
  Input<double>& a = add_input<double>("a", "ones");
  Input<double>& b = add_input<double>("b", "tens");
  Input<double>& c = add_input<double>("c", "hundreds");
  Input<double>* d = nullptr;
  Output<double>& out = add_output<double>("out", "weighted sum", [this](double& y, Tick t) {
    ++computes;
    y = a(t) + 10 * b(t) + 100 * c(t) + (d ? 1000 * (*d)(t) : 0.0);
  });
  void add_d() { d = &add_input<double>("d", "thousands"); }
};

// out = a + b + c on vectors of the declared size 2 (reads past a shorter vector if the
// kernel let one through).
class VecSum3 final : public Entity {
public:
  VecSum3(Graph& g, std::string name) : Entity(g, std::move(name), "VecSum3", "a + b + c") {
    for (Input<Eigen::VectorXd>* in : {&a, &b, &c}) in->set_shape({2, 1});
    out.set_shape({2, 1});
  }
  Input<Eigen::VectorXd>& a = add_input<Eigen::VectorXd>("a", "term");
  Input<Eigen::VectorXd>& b = add_input<Eigen::VectorXd>("b", "term");
  Input<Eigen::VectorXd>& c = add_input<Eigen::VectorXd>("c", "term");
  Output<Eigen::VectorXd>& out = add_output<Eigen::VectorXd>("out", "a + b + c", [this](Eigen::VectorXd& y, Tick t) {
    y = a(t) + b(t) + c(t);
  });
};

class Dependencies : public ::testing::TestWithParam<bool> {
protected:
  Graph g;
  void SetUp() override { g.set_evaluation_plans(GetParam()); }
};

}  // namespace

// Two declared dependencies (inline), then three (spilled), then one (inline again): at
// each step, exactly the declared inputs trigger a compute, and the value is the sum of
// what the inputs hold.
TEST_P(Dependencies, DeclaringThemAgainChangesWhatTriggersACompute) {
  auto& src = g.add<TickSource>("src");
  auto& w = g.add<Weighted>("w");
  g.plug(src.out, w.a);
  w.b.set_constant(2.0);
  w.c.set_constant(3.0);
  w.out.depends_on({&w.a, &w.b});
  EXPECT_EQ(w.out(1), 1 + 20 + 300);
  EXPECT_EQ(w.out(2), 2 + 20 + 300);  // a moved (time-dependent source)
  const int before_c = w.computes;
  w.c.set_constant(4.0);  // not a dependency: the value stands
  EXPECT_EQ(w.out(2), 2 + 20 + 300);
  EXPECT_EQ(w.computes, before_c);

  w.out.depends_on({&w.a, &w.b, &w.c});  // spilled
  EXPECT_EQ(w.out(2), 2 + 20 + 400);      // declared again: recomputed
  const int before = w.computes;
  EXPECT_EQ(w.out(2), 2 + 20 + 400);
  EXPECT_EQ(w.computes, before);
  w.c.set_constant(5.0);
  EXPECT_EQ(w.out(2), 2 + 20 + 500);
  EXPECT_EQ(w.out(3), 3 + 20 + 500);
  EXPECT_EQ(w.out(3), 3 + 20 + 500);
  EXPECT_EQ(w.computes, before + 2);

  w.out.depends_on({&w.b});  // inline again, no time-dependent source left
  EXPECT_EQ(w.out(4), 4 + 20 + 500);
  const int settled = w.computes;
  EXPECT_EQ(w.out(5), 4 + 20 + 500);  // a moves, but is no dependency: held
  EXPECT_EQ(w.computes, settled);
  w.b.set_constant(7.0);
  EXPECT_EQ(w.out(6), 6 + 70 + 500);
  EXPECT_EQ(w.computes, settled + 1);
}

// An input added after the output was read (the default: every input) is a dependency
// from then on: unset it is an error naming it, set it is read and triggers computes.
TEST_P(Dependencies, AnInputAddedAfterAReadIsADependency) {
  auto& w = g.add<Weighted>("w");
  w.a.set_constant(1.0);
  w.b.set_constant(2.0);
  w.c.set_constant(3.0);
  EXPECT_EQ(w.out(0), 321);
  w.add_d();
  EXPECT_THAT(error_of([&] { w.out(1); }), HasSubstr("input w.d (double) is neither plugged nor set"));
  w.d->set_constant(4.0);
  EXPECT_EQ(w.out(1), 4321);
  const int before = w.computes;
  EXPECT_EQ(w.out(2), 4321);
  EXPECT_EQ(w.computes, before);
  w.d->set_constant(5.0);
  EXPECT_EQ(w.out(3), 5321);
  EXPECT_EQ(w.computes, before + 1);
}

// The third of three dependencies (a spilled check) fed by a source whose size plug()
// could not check: a wrong size is caught before the compute reads it, as for the first.
TEST_P(Dependencies, ASpilledDependencyOfUnknownSizeIsCheckedWhenRead) {
  auto& clock2 = g.add<VecClock>("two", 2);
  auto& clock3 = g.add<VecClock>("three", 3);
  auto& p = g.add<VecPass>("p");  // its size is not known when it is plugged
  auto& s = g.add<VecSum3>("s");
  g.plug(clock2.out, s.a);
  g.plug(clock2.out, s.b);
  g.plug(p.out, s.c);
  g.plug(clock2.out, p.u);
  EXPECT_EQ(s.out(1), Eigen::Vector2d(3, 6));
  EXPECT_EQ(s.out(2), Eigen::Vector2d(6, 12));
  g.plug(clock3.out, p.u);
  EXPECT_THAT(error_of([&] { s.out(3); }), HasSubstr("p.out gives a vector[3] but s.c needs a vector[2]"));
  g.plug(clock2.out, p.u);  // fixed: the graph works again
  EXPECT_EQ(s.out(4), Eigen::Vector2d(12, 24));
}

// A check sees a dependency as moved when its serial is newer than the output's own. A
// source plugged in that computed before the output did (an older serial) is still a
// change: the output computes again, inline and spilled.
TEST_P(Dependencies, ASourceComputedBeforeItsReaderIsSeenWhenPluggedIn) {
  auto& early = g.add<Scale>("early");
  early.u.set_constant(5.0);
  EXPECT_EQ(early.out(0), 5.0);  // the oldest serial of the graph
  auto& other = g.add<Scale>("other");
  other.u.set_constant(1.0);
  auto& r = g.add<Scale>("r");
  g.plug(other.out, r.u);
  EXPECT_EQ(r.out(0), 1.0);
  EXPECT_EQ(r.out(1), 1.0);
  const int before = r.computes;
  g.plug(early.out, r.u);
  EXPECT_EQ(r.out(2), 5.0);
  EXPECT_EQ(r.computes, before + 1);
  EXPECT_EQ(r.out(3), 5.0);
  EXPECT_EQ(r.computes, before + 1) << "nothing moved since";

  auto& w = g.add<Weighted>("w");  // three dependencies: spilled links
  g.plug(other.out, w.a);
  g.plug(other.out, w.b);
  g.plug(other.out, w.c);
  EXPECT_EQ(w.out(4), 111.0);
  g.plug(early.out, w.c);
  EXPECT_EQ(w.out(5), 511.0);
  g.plug(early.out, w.a);
  EXPECT_EQ(w.out(6), 515.0);
}

// Serials of a rate group come from its own counter. An entity moved into another group
// computes again and draws its constants anew there, so that a change after the move is
// seen even where the old group's counter was far ahead of the new one's.
TEST_P(Dependencies, AChangeAfterAMoveToAnotherGroupIsSeen) {
  auto& slow = g.add_group("slow", {.period = 10});
  auto& busy = g.add<TickSource>("busy");
  for (Tick t = 0; t < 1000; ++t) busy.out(t);  // the base group's counter far ahead
  auto& c = g.add<Scale>("c");
  c.u.set_constant(1.0);
  auto& s = g.add<Scale>("s");
  g.plug(c.out, s.u);
  EXPECT_EQ(s.out(0), 1.0);
  g.assign_with_boundaries({&c, &s}, slow);
  EXPECT_EQ(s.out(1), 1.0);
  c.u.set_constant(3.0);
  EXPECT_EQ(s.out(2), 3.0);
  c.set_parameter("gain", Value(2.0));
  EXPECT_EQ(s.out(3), 6.0);
}

INSTANTIATE_TEST_SUITE_P(PlansAndRecursion, Dependencies, ::testing::Values(true, false),
                         [](const auto& p) { return p.param ? "plans" : "recursion"; });

// What a tick reads and writes of an output (its check's stamps, its serial, the count of
// its dependencies, the inline callable, the value) is one cache line, the output's last:
// a value of type double and a vector both sit on it.
template <class T>
void expect_value_on_the_hot_line() {
  struct Holder final : Entity {
    Holder(Graph& graph, std::string name) : Entity(graph, std::move(name), "Holder") {}
    Output<T>& out = add_output<T>("out", "a value", [](T&, Tick) {});
  };
  Graph g;
  auto& h = g.add<Holder>("h");
  const auto value_offset = reinterpret_cast<const char*>(&h.out.cached()) - reinterpret_cast<const char*>(&h.out);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(&h.out) % 64, 0u);
  EXPECT_EQ(sizeof(OutputBase) % 64, 0u);
  EXPECT_GE(value_offset, static_cast<std::ptrdiff_t>(sizeof(OutputBase) - 64));
  EXPECT_LE(value_offset + static_cast<std::ptrdiff_t>(sizeof(T)), static_cast<std::ptrdiff_t>(sizeof(OutputBase)));
}

TEST(OutputLayout, ADoubleValueIsOnTheHotLine) { expect_value_on_the_hot_line<double>(); }
TEST(OutputLayout, AVectorValueIsOnTheHotLine) { expect_value_on_the_hot_line<Eigen::VectorXd>(); }
// A double's value ends the hot line, after the callable (a vector's, 16 bytes, ends it
// before the callable).
TEST(OutputLayout, ADoubleValueEndsTheHotLine) {
  Graph g;
  auto& n = g.add<Add>("n");
  const auto value_offset = reinterpret_cast<const char*>(&n.out.cached()) - reinterpret_cast<const char*>(&n.out);
  EXPECT_EQ(static_cast<std::size_t>(value_offset), sizeof(OutputBase) - sizeof(double));
}

// An input is four words (its source and the graph's epoch among them) and a graph lays
// its inputs out in creation order, 32 bytes apart: two share a cache line, so that a
// compute reading two inputs touches one line (docs/kernel.md).
std::uintptr_t address(const InputBase& in) { return reinterpret_cast<std::uintptr_t>(&in); }

TEST(InputLayout, AnInputIsHalfACacheLine) {
  EXPECT_EQ(sizeof(InputBase), 32u);
  EXPECT_EQ(sizeof(Input<double>), 32u);
  EXPECT_EQ(sizeof(Input<Eigen::MatrixXd>), 32u);
  EXPECT_EQ(sizeof(Input<std::string>), 32u);
}

TEST(InputLayout, AnEntitysInputsAreAdjacentInCreationOrder) {
  Graph g;
  auto& w = g.add<Weighted>("w");
  EXPECT_EQ(address(w.a) % 64, 0u);  // the graph's first input starts a line
  EXPECT_EQ(address(w.b), address(w.a) + 32);
  EXPECT_EQ(address(w.c), address(w.a) + 64);
  // The next entity's inputs follow (c and the next's first share a line), across the
  // entities and outputs created in between.
  auto& n = g.add<Add>("n");
  EXPECT_EQ(address(n.a), address(w.c) + 32);
  EXPECT_EQ(address(n.b), address(w.c) + 64);
  // An input added after the graph was read goes on after the others.
  w.a.set_constant(1.0);
  w.b.set_constant(2.0);
  w.c.set_constant(3.0);
  EXPECT_EQ(w.out(0), 321);
  w.add_d();
  EXPECT_EQ(address(*w.d), address(n.b) + 32);
}

// The inputs of a deleted entity leave slots that the next inputs take (a shell session
// that deletes and creates does not grow the graph's block); their values are theirs.
TEST(InputLayout, ADeletedEntitysSlotsAreReused) {
  Graph g;
  auto& src = g.add<TickSource>("src");
  auto& first = g.add<Add>("first");
  const std::uintptr_t slots[2] = {address(first.a), address(first.b)};
  auto& keep = g.add<Scale>("keep");
  g.plug(src.out, keep.u);
  g.remove("first");
  auto& again = g.add<Add>("again");
  const std::uintptr_t reused[2] = {address(again.a), address(again.b)};
  EXPECT_TRUE((reused[0] == slots[0] && reused[1] == slots[1]) || (reused[0] == slots[1] && reused[1] == slots[0]));
  EXPECT_THAT(error_of([&] { again.out(1); }), HasSubstr("input again.a (double) is neither plugged nor set"));
  g.plug(src.out, again.a);
  again.b.set_constant(0.5);
  EXPECT_EQ(again.out(7), 7.5);
  EXPECT_EQ(keep.out(7), 7.0);
}

// Each graph has its own block: two graphs built side by side keep their inputs apart and
// can go in either order.
TEST(InputLayout, GraphsSideBySideHaveTheirOwnInputs) {
  auto first = std::make_unique<Graph>();
  auto second = std::make_unique<Graph>();
  auto& a = first->add<Add>("n");
  auto& b = second->add<Add>("n");
  auto& a2 = first->add<Add>("m");
  EXPECT_EQ(address(a2.a), address(a.b) + 32);  // the other graph's input is not in between
  a.a.set_constant(1.0);
  a.b.set_constant(2.0);
  b.a.set_constant(10.0);
  b.b.set_constant(20.0);
  first.reset();
  EXPECT_EQ(b.out(0), 30.0);
  second.reset();
}

// Many entities (more than one block of slots), deleted and created in turns, with a
// plan read each time: every input keeps its own source or constant.
TEST(InputLayout, InputsOverManyBlocksKeepTheirWiring) {
  Graph g;
  auto& src = g.add<TickSource>("src");
  std::vector<Add*> nodes;
  for (int i = 0; i < 300; ++i) {
    auto& n = g.add<Add>("n" + std::to_string(i));
    g.plug(i == 0 ? src.out : nodes.back()->out, n.a);
    n.b.set_constant(static_cast<double>(i));
    nodes.push_back(&n);
  }
  // out_i = t + sum_{k <= i} k
  for (Tick t = 1; t <= 3; ++t) EXPECT_EQ((nodes.back()->out)(t), static_cast<double>(t) + 299.0 * 300.0 / 2);
  for (int i = 299; i >= 150; --i) g.remove("n" + std::to_string(i));
  nodes.resize(150);
  for (int i = 150; i < 300; ++i) {
    auto& n = g.add<Add>("m" + std::to_string(i));
    g.plug(nodes.back()->out, n.a);
    n.b.set_constant(static_cast<double>(i));
    nodes.push_back(&n);
  }
  for (Tick t = 4; t <= 6; ++t) EXPECT_EQ((nodes.back()->out)(t), static_cast<double>(t) + 299.0 * 300.0 / 2);
}
