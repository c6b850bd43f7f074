// The std plugin's Sequencer: phases switched inside the tick. Each action and condition
// kind, the exact tick a transition takes effect (decided on tick t's signals, seen from
// t + 1), the errors of bad declarations, and a transition that allocates nothing.
#include "allocation_counter.hpp"
#include "test_entities.hpp"

#include "sotvsa/kernel/rate_group.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace sotvsa;
using namespace sotvsa::test;
using Eigen::VectorXd;
using testing::HasSubstr;

namespace {

// A bool parameter, a double and a vector input: out = on ? [level, ref...] : [-1, ref...].
class Switch final : public Entity {
public:
  Switch(Graph& g, std::string name) : Entity(g, std::move(name), "Switch", "a switch for the tests") {
    add_parameter("on", on, "switch");
    level.set_default(0.0);
    ref.set_shape({2, 1});
    ref.set_default(VectorXd(VectorXd::Zero(2)));
  }
  bool on = false;
  Input<double>& level = add_input<double>("level", "a number");
  Input<VectorXd>& ref = add_input<VectorXd>("ref", "a reference of 2");
  Output<VectorXd>& out = add_output<VectorXd>("out", "[on ? level : -1, ref]", [this](VectorXd& y, Tick t) {
    y.resize(3);
    y[0] = on ? level(t) : -1.0;
    y.tail(2) = ref(t);
  });
};

Value vector(std::initializer_list<double> xs) {
  VectorXd v(static_cast<Eigen::Index>(xs.size()));
  Eigen::Index i = 0;
  for (double x : xs) v[i++] = x;
  return v;
}
Value text(const char* s) { return Value(std::string(s)); }
Value integer(std::int64_t i) { return Value(i); }

class SequencerTest : public testing::Test {
protected:
  void SetUp() override { load_std(); }
  Graph g{1e-3};  // 1 ms ticks: seconds read as tick counts
  Entity& seq() { return g.entity("seq"); }
  Entity& make() { return g.create("Sequencer", "seq"); }
  void phases(std::initializer_list<const char*> names) {
    for (const char* n : names) seq().call("add_phase", {text(n)});
  }
  // What the sequencer says when it refuses `command` with `args`.
  std::string refusal(const std::string& command, const std::vector<Value>& args) {
    return error_of([&] { seq().call(command, args); });
  }
  std::int64_t phase_at(Tick t) { return output<std::int64_t>(g, "seq.phase")(t); }
  double entered(std::size_t i) { return vec(g, "seq.entered", g.now())[static_cast<Eigen::Index>(i)]; }
  // Runs ticks one by one, recording the phase each tick ran in.
  std::vector<std::int64_t> run_phases(int ticks) {
    g.prepare();  // enters the first phase, as a run does
    std::vector<std::int64_t> out;
    for (int i = 0; i < ticks; ++i) {
      out.push_back(phase_at(g.now()));
      g.step();
    }
    return out;
  }
  // Runs ticks one by one, recording what `path` computed in each (its cache after the
  // tick: reading a past tick again would recompute it with the values of now).
  std::vector<VectorXd> run_values(const std::string& path, int ticks) {
    g.prepare();
    std::vector<VectorXd> out;
    for (int i = 0; i < ticks; ++i) {
      g.step();
      out.push_back(output<VectorXd>(g, path).cached());
    }
    return out;
  }
};

}  // namespace

// ---- timing ------------------------------------------------------------------------------

TEST_F(SequencerTest, ExitAfterMakesAPhaseLastExactlyItsTicks) {
  make();
  g.add_sink(g.signal("seq.phase"));
  phases({"a", "b", "c"});
  seq().call("exit_after", {text("a"), Value(0.010), text("")});
  seq().call("exit_after", {text("b"), Value(0.005), text("")});
  const auto ran = run_phases(20);
  for (int t = 0; t < 20; ++t) EXPECT_EQ(ran[t], t < 10 ? 0 : t < 15 ? 1 : 2) << "tick " << t;
  EXPECT_EQ(entered(0), 0);
  EXPECT_EQ(entered(1), 10);
  EXPECT_EQ(entered(2), 15);
  EXPECT_TRUE(output<bool>(g, "seq.done")(g.now()));
  EXPECT_DOUBLE_EQ(output<double>(g, "seq.time")(g.now()), 0.005);  // tick 20, 5 ticks into c
  EXPECT_EQ(std::get<std::string>(*seq().call("current", {})), "c");
  EXPECT_EQ(std::get<std::string>(*seq().call("phase_name", {integer(1)})), "b");
}

TEST_F(SequencerTest, TheFirstPhaseStartsAtTheFirstRunAndLaterRunsGoOn) {
  g.run(7);  // before the Sequencer exists
  make();
  phases({"a", "b"});
  seq().call("exit_after", {text("a"), Value(0.004), text("")});
  EXPECT_EQ(phase_at(g.now()), -1);
  g.run(3);
  EXPECT_EQ(entered(0), 7);
  g.run(3);  // a second run continues the phase
  EXPECT_EQ(entered(1), 11);
}

TEST_F(SequencerTest, ATransitionDecidedAtTickTIsSeenFromTickTPlusOne) {
  Entity& step = g.create("Step", "step");
  step.set_parameter("start", Value(0.020));  // out = 1 from tick 20 on
  Entity& gain = g.create("Gain", "gain");
  gain.set_parameter("k", Value(1.0));
  g.plug("step.out", "gain.u");
  g.add_sink(g.signal("gain.out"));
  make();
  phases({"wait", "boost"});
  seq().call("exit_when", {text("wait"), text("step.out"), integer(0), text(">"), Value(0.5), Value(0.0), text("")});
  seq().call("set_number", {text("boost"), text("gain.k"), Value(3.0)});
  const auto out = run_values("gain.out", 25);
  EXPECT_EQ(out[19][0], 0.0);
  EXPECT_EQ(out[20][0], 1.0);  // tick 20: the step is up, the exit holds, k is still 1
  EXPECT_EQ(out[21][0], 3.0);  // tick 21: the first tick of boost sees k = 3
  EXPECT_EQ(entered(1), 21);
}

// ---- actions -------------------------------------------------------------------------------

TEST_F(SequencerTest, SetsBoolAndNumberParametersAndVectorAndNumberConstants) {
  auto& sw = g.add<Switch>("sw");
  g.add_sink(sw.out);
  make();
  phases({"off", "on"});
  seq().call("exit_after", {text("off"), Value(0.002), text("")});
  seq().call("set_bool", {text("on"), text("sw.on"), Value(true)});
  seq().call("set_number", {text("on"), text("sw.level"), Value(std::int64_t{4})});  // an int converts
  seq().call("set_vector", {text("on"), text("sw.ref"), vector({5, 6})});
  const auto out = run_values("sw.out", 3);
  EXPECT_EQ(out[1], (VectorXd(3) << -1, 0, 0).finished());
  EXPECT_EQ(out[2], (VectorXd(3) << 4, 5, 6).finished());
}

TEST_F(SequencerTest, SetsAConstantOverAPlugAndPlugsAndUnplugsInputs) {
  auto& sw = g.add<Switch>("sw");
  Entity& c = g.create("Constant", "c");
  c.set_parameter("value", vector({7, 8}));
  g.add_sink(sw.out);
  make();
  phases({"a", "plugged", "constant", "unplugged"});
  for (const char* p : {"a", "plugged", "constant"}) seq().call("exit_after", {text(p), Value(0.001), text("")});
  seq().call("plug", {text("plugged"), text("c.out"), text("sw.ref")});
  seq().call("set_vector", {text("constant"), text("sw.ref"), vector({1, 2})});
  seq().call("plug", {text("unplugged"), text("c.out"), text("sw.ref")});
  seq().call("unplug", {text("unplugged"), text("sw.ref")});  // in order: plugged, then back to the default
  const auto out = run_values("sw.out", 4);
  EXPECT_EQ(out[0].tail(2), VectorXd::Zero(2));
  EXPECT_EQ(out[1].tail(2), (VectorXd(2) << 7, 8).finished());
  EXPECT_EQ(out[2].tail(2), (VectorXd(2) << 1, 2).finished());
  EXPECT_FALSE(sw.ref.plugged());
  EXPECT_EQ(out[3].tail(2), VectorXd::Zero(2));
}

TEST_F(SequencerTest, SetFromHoldsASignalsValueAtTheDecidingTick) {
  auto& sw = g.add<Switch>("sw");
  Entity& clock = g.create("Integrator", "clock");  // x(t) = t dt (u = 1)
  g.set_constant(g.signal("clock.u"), vector({1}));
  g.add_sink(sw.out);
  make();
  phases({"a", "held"});
  seq().call("exit_after", {text("a"), Value(0.005), text("")});
  seq().call("set_from", {text("held"), text("sw.level"), text("clock.x")});
  seq().call("set_bool", {text("held"), text("sw.on"), Value(true)});
  const auto out = run_values("sw.out", 10);
  EXPECT_EQ(out[4][0], -1.0);
  EXPECT_DOUBLE_EQ(out[5][0], 0.004);  // x at tick 4, the last of a
  EXPECT_DOUBLE_EQ(out[9][0], 0.004);  // held
  (void)clock;
}

TEST_F(SequencerTest, CallsACommandWithFixedArguments) {
  Entity& p = g.create("Polynomial", "p");
  make();
  phases({"a", "b"});
  seq().call("exit_after", {text("a"), Value(0.003), text("")});
  seq().call("call", {text("b"), text("p"), text("cubic")});
  for (double x : {2.0, 4.0, 0.0, 1.0}) seq().call("arg_number", {Value(x)});
  g.add_sink(g.signal("p.out"));
  const auto out = run_values("p.out", 4);
  EXPECT_EQ(out[2][0], 0.0);  // the default polynomial, 0
  const double s = 0.003;     // cubic(2 -> 4 over [0, 1] s) set at the entry of b (tick 3)
  EXPECT_DOUBLE_EQ(out[3][0], 2.0 + 2.0 * (3 * s * s - 2 * s * s * s));
  (void)p;
}

TEST_F(SequencerTest, CallsACommandWithArgumentsReadFromSignalsAtTheDecidingTick) {
  Entity& h = g.create("HermiteSegment", "h");
  h.call("segment", {vector({0, 0, 0}), vector({0, 0, 0}), vector({0, 0, 0}), vector({0, 0, 0}), Value(0.0), Value(1.0)});
  g.create("Integrator", "clock").set_parameter("initial", vector({0, 0, 0}));  // x(t) = [t, 2t, 3t] dt
  g.set_constant(g.signal("clock.u"), vector({1, 2, 3}));
  g.add_sink(g.signal("h.p"));
  make();
  phases({"a", "move"});
  seq().call("exit_after", {text("a"), Value(0.006), text("")});
  // segment_from(p0 = [10, 20, x2], v0 = x, dp = [1, 1, 1], v1 = 0, t0 = entry, t1 = entry + 0.1)
  seq().call("call", {text("move"), text("h"), text("segment_from")});
  seq().call("arg_vector", {vector({10, 20, 0})});
  seq().call("arg_fill", {integer(2), text("clock.x"), integer(2)});
  seq().call("arg_signal", {text("clock.x")});
  seq().call("arg_vector", {vector({1, 1, 1})});
  seq().call("arg_vector", {vector({0, 0, 0})});
  seq().call("arg_time", {Value(0.0)});
  seq().call("arg_time", {Value(0.1)});
  g.run(8);
  const double x5 = 0.005;  // the clock at tick 5, the last of a
  EXPECT_EQ(std::get<VectorXd>(h.get_parameter("p0")), (VectorXd(3) << 10, 20, 3 * x5).finished());
  EXPECT_EQ(std::get<VectorXd>(h.get_parameter("v0")), (VectorXd(3) << x5, 2 * x5, 3 * x5).finished());
  EXPECT_EQ(std::get<VectorXd>(h.get_parameter("p1")), (VectorXd(3) << 11, 21, 1 + 3 * x5).finished());
  EXPECT_DOUBLE_EQ(std::get<double>(h.get_parameter("t0")), 0.006);  // the entry tick's time
  EXPECT_DOUBLE_EQ(std::get<double>(h.get_parameter("t1")), 0.106);
  EXPECT_EQ(vec(g, "h.p", 6), (VectorXd(3) << 10, 20, 3 * x5).finished());
}

TEST_F(SequencerTest, AnElementOfASignalIsANumberArgument) {
  Entity& p = g.create("Polynomial", "p");
  g.create("Integrator", "clock").set_parameter("initial", vector({0, 0}));
  g.set_constant(g.signal("clock.u"), vector({1, 100}));
  make();
  phases({"a", "b"});
  seq().call("exit_after", {text("a"), Value(0.002), text("")});
  seq().call("call", {text("b"), text("p"), text("cubic")});
  seq().call("arg_element", {text("clock.x"), integer(1)});  // from = 100 t dt at tick 1
  seq().call("arg_number", {Value(0.0)});
  seq().call("arg_time", {Value(0.0)});
  seq().call("arg_time", {Value(1.0)});
  g.run(3);
  EXPECT_DOUBLE_EQ(vec(g, "p.out", 2)[0], 0.1);
  (void)p;
}

// ---- conditions ----------------------------------------------------------------------------

TEST_F(SequencerTest, AContactEventIsTheSumOfFlagsAfterAMinimumTime) {
  // two "contacts": steps at 3 ms and 30 ms; the phase ends at the first contact after 10 ms
  for (auto [name, start] : {std::pair{"left", 0.003}, std::pair{"right", 0.030}}) {
    g.create("Step", name).set_parameter("start", Value(start));
  }
  g.create("Concatenation", "contacts");
  g.plug("left.out", "contacts.a");
  g.plug("right.out", "contacts.b");
  g.create("Step", "late").set_parameter("start", Value(0.015));
  make();
  phases({"flight", "landing"});
  seq().call("exit_when", {text("flight"), text("contacts.out"), integer(-1), text(">"), Value(0.0), Value(0.010), text("")});
  g.run(20);
  EXPECT_EQ(entered(1), 10);  // tick 9 is the 10th of the phase: the sum (1) counts from then

  Graph h(1e-3);
  h.create("Step", "up").set_parameter("start", Value(0.015));
  Entity& s = h.create("Sequencer", "seq");
  s.call("add_phase", {text("flight")});
  s.call("add_phase", {text("landing")});
  s.call("exit_when", {text("flight"), text("up.out"), integer(-1), text(">"), Value(0.0), Value(0.010), text("")});
  h.run(20);
  EXPECT_EQ(vec(h, "seq.entered", h.now())[1], 16);  // after the minimum: the contact's own tick (15) decides
}

TEST_F(SequencerTest, ACrossingWaitsForTheSignalToCrossAndALevelDoesNot) {
  // a pulse train high on [0, 5) and [10, 15) ms: a level > 0.5 holds at once, a rise at 10
  for (const char* name : {"level", "rise", "fall"}) {
    Graph h(1e-3);
    Entity& pulse = h.create("PulseTrain", "pulse");
    pulse.set_parameter("period", Value(0.010));
    pulse.set_parameter("duty", Value(0.5));
    Entity& s = h.create("Sequencer", "seq");
    s.call("add_phase", {text("a")});
    s.call("add_phase", {text("b")});
    const std::string op = std::string(name) == "level" ? ">" : std::string(name) == "rise" ? "rises" : "falls";
    s.call("exit_when", {text("a"), text("pulse.out"), integer(0), Value(op), Value(0.5), Value(0.0), text("")});
    h.run(20);
    const double want = op == ">" ? 1 : op == "rises" ? 11 : 6;
    EXPECT_EQ(vec(h, "seq.entered", h.now())[1], want) << op;
  }
}

TEST_F(SequencerTest, TheFirstExitThatHoldsWinsAndTargetsAreNamedPhases) {
  make();
  g.entity("seq").set_parameter("history", Value(std::int64_t{5}));
  phases({"a", "b", "c"});
  seq().call("exit_after", {text("a"), Value(0.002), text("c")});   // declared first: wins
  seq().call("exit_after", {text("a"), Value(0.002), text("b")});
  seq().call("exit_after", {text("c"), Value(0.001), text("a")});   // a cycle a -> c -> a ...
  g.run(20);
  const auto log = std::get<Eigen::MatrixXd>(*seq().call("entries", {}));
  ASSERT_EQ(log.rows(), 5);  // at most `history` rows kept
  const double want[5][2] = {{0, 0}, {2, 2}, {0, 3}, {2, 5}, {0, 6}};
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(log(i, 0), want[i][0]);
    EXPECT_EQ(log(i, 1), want[i][1]);
  }
  EXPECT_TRUE(std::isnan(entered(1)));  // b: never entered
}

TEST_F(SequencerTest, RestartEntersTheFirstPhaseAgainAtTheNextRun) {
  make();
  phases({"a", "b"});
  seq().call("exit_after", {text("a"), Value(0.002), text("")});
  g.run(5);
  EXPECT_EQ(phase_at(g.now()), 1);
  seq().call("restart", {});
  g.run(1);
  EXPECT_EQ(entered(0), 5);
  EXPECT_TRUE(std::isnan(entered(1)));
}

TEST_F(SequencerTest, ItListsTheEntitiesItActsOn) {
  g.add<Switch>("sw");
  g.create("Polynomial", "p");
  g.create("Constant", "c").set_parameter("value", vector({0, 0}));
  make();
  phases({"a", "b"});
  seq().call("set_bool", {text("b"), text("sw.on"), Value(true)});
  seq().call("call", {text("a"), text("p"), text("cubic")});
  seq().call("plug", {text("b"), text("c.out"), text("sw.ref")});
  EXPECT_EQ(std::get<std::string>(*seq().call("targets", {})), "p sw");
  EXPECT_THAT(std::get<std::string>(*seq().call("describe", {})), HasSubstr("on entry: plug c.out -> sw.ref"));
}

// ---- errors --------------------------------------------------------------------------------

TEST_F(SequencerTest, BadTargetsAreNamedWithWhatExists) {
  g.add<Switch>("sw");
  make();
  phases({"a"});
  EXPECT_THAT(refusal("set_bool", {text("a"), text("sv.on"), Value(true)}), HasSubstr("no entity named 'sv'"));
  const std::string unknown = refusal("set_bool", {text("a"), text("sw.of"), Value(true)});
  EXPECT_THAT(unknown, HasSubstr("has no parameter or input 'of'"));
  EXPECT_THAT(unknown, HasSubstr("on, level, ref"));
  EXPECT_THAT(refusal("set_number", {text("a"), text("sw.on"), Value(2.5)}),
              HasSubstr("parameter sw.on is a bool, got a double"));
  EXPECT_THAT(refusal("set_vector", {text("a"), text("sw.ref"), vector({1, 2, 3})}), HasSubstr("sw.ref"));
  EXPECT_THAT(refusal("set_bool", {text("a"), text("sw.out"), Value(true)}), HasSubstr("sw.out is an output"));
  EXPECT_THAT(refusal("set_bool", {text("b"), text("sw.on"), Value(true)}), HasSubstr("no phase 'b'"));
  EXPECT_THAT(refusal("exit_when",
                      {text("a"), text("sw.nope"), integer(0), text(">"), Value(0.0), Value(0.0), text("")}),
              HasSubstr("has no signal 'nope'"));
  EXPECT_THAT(refusal("exit_when",
                      {text("a"), text("sw.out"), integer(0), text("=="), Value(0.0), Value(0.0), text("")}),
              HasSubstr("unknown comparison '=='"));
  EXPECT_THAT(refusal("add_phase", {text("a")}), HasSubstr("declared twice"));
}

TEST_F(SequencerTest, PlugsAreCheckedWhenDeclared) {
  auto& sw = g.add<Switch>("sw");
  g.create("Constant", "three").set_parameter("value", vector({1, 2, 3}));
  g.create("Gain", "gain");
  g.plug("sw.out", "gain.u");
  make();
  phases({"a"});
  EXPECT_THAT(refusal("plug", {text("a"), text("seq.phase"), text("sw.ref")}), HasSubstr("the types differ"));
  EXPECT_THAT(refusal("plug", {text("a"), text("three.out"), text("sw.ref")}),
              HasSubstr("cannot plug three.out (vector[3]) into sw.ref (vector[2]): the sizes differ"));
  EXPECT_THAT(refusal("plug", {text("a"), text("gain.out"), text("sw.ref")}), HasSubstr("would close a cycle"));
  EXPECT_THAT(refusal("plug", {text("a"), text("sw.ref"), text("gain.u")}), HasSubstr("it is an input"));
  (void)sw;
}

TEST_F(SequencerTest, CallArgumentsAreCheckedAgainstTheCommand) {
  g.create("HermiteSegment", "h");
  g.create("Constant", "c");
  make();
  phases({"a"});
  EXPECT_THAT(refusal("call", {text("a"), text("h"), text("segmnet")}), HasSubstr("has no command 'segmnet'"));
  EXPECT_THAT(refusal("arg_number", {Value(1.0)}), HasSubstr("without a call"));
  seq().call("call", {text("a"), text("h"), text("segment")});
  EXPECT_THAT(refusal("arg_bool", {Value(true)}), HasSubstr("argument 'p0' must be a vector, got a bool"));
  EXPECT_THAT(refusal("arg_time", {Value(0.0)}), HasSubstr("a time is a double"));
  seq().call("arg_signal", {text("c.out")});
  EXPECT_THAT(refusal("arg_fill", {integer(3), text("c.out"), integer(0)}),
              HasSubstr("past the vector argument's 1 elements"));
  EXPECT_THAT(error_of([&] { g.run(1); }), HasSubstr("has 1 of its 6 arguments: missing v0, p1, v1, t0, t1"));
}

TEST_F(SequencerTest, ExitsMustGoToDeclaredPhasesAndNothingIsDeclaredWhileRunning) {
  make();
  phases({"a", "b"});
  seq().call("exit_after", {text("a"), Value(0.001), text("c")});
  EXPECT_THAT(error_of([&] { g.run(1); }), HasSubstr("goes to phase 'c', which is not declared"));
  Graph h(1e-3);
  Entity& s = h.create("Sequencer", "seq");
  s.call("add_phase", {text("a")});
  s.call("exit_after", {text("a"), Value(0.001), text("")});
  EXPECT_THAT(error_of([&] { h.run(1); }), HasSubstr("goes to the next phase, and there is none"));
  s.call("add_phase", {text("b")});
  h.run(1);
  EXPECT_THAT(error_of([&] { s.call("add_phase", {text("c")}); }), HasSubstr("the sequence is running"));
}

TEST_F(SequencerTest, AnActionRefusedInTheTickSaysWhichPhaseAndTick) {
  g.create("HermiteSegment", "h");
  make();
  phases({"a", "b"});
  seq().call("exit_after", {text("a"), Value(0.002), text("")});
  seq().call("call", {text("b"), text("h"), text("segment")});
  for (int i = 0; i < 4; ++i) seq().call("arg_vector", {vector({0})});
  seq().call("arg_number", {Value(1.0)});
  seq().call("arg_number", {Value(0.5)});  // t1 < t0: refused by the command
  const std::string msg = error_of([&] { g.run(5); });
  EXPECT_THAT(msg, HasSubstr("seq entering phase 'b' at tick 2"));
  EXPECT_THAT(msg, HasSubstr("t1 must be greater than t0"));
}

TEST_F(SequencerTest, ADeletedTargetStopsTheNextRunWithAMessage) {
  g.add<Switch>("sw");
  make();
  phases({"a"});
  seq().call("set_bool", {text("a"), text("sw.on"), Value(true)});
  g.remove("sw");
  EXPECT_THAT(error_of([&] { g.run(1); }), HasSubstr("acts on an entity that was deleted"));
}

TEST_F(SequencerTest, FromTheBaseGroupItActsOnASlowerGroupAtThatGroupsNextTick) {
  for (bool threaded : {false, true}) {
    Graph g2{1e-3};
    auto& sw = g2.add<Switch>("sw");
    auto& slow = g2.add_group("slow", {.period = 10, .latency = 10});
    g2.assign(sw, slow);
    auto& seq = g2.create("Sequencer", "seq");
    for (const char* n : {"a", "b"}) seq.call("add_phase", {text(n)});
    seq.call("exit_after", {text("a"), Value(0.013), text("")});  // b entered at tick 13
    seq.call("set_bool", {text("b"), text("sw.on"), Value(true)});
    seq.call("set_number", {text("b"), text("sw.level"), Value(5.0)});
    BoundaryBase& seen = g2.add_boundary(sw.out, g2.base_group());
    g2.add_sink(seen.output());
    RunOptions o;
    o.group_threads = threaded ? RunOptions::GroupThreads::threads : RunOptions::GroupThreads::inline_;
    std::vector<double> first;  // sw.out[0] as the base group sees it, per tick
    g2.prepare();
    for (Tick t = 0; t < 50; ++t) {
      g2.run(1, o);
      first.push_back(output<VectorXd>(g2, seen.name() + ".out").cached()[0]);
    }
    EXPECT_EQ(vec(g2, "seq.entered", g2.now())[1], 13.0);
    // the group's tick 20 is the first after the entry's commit (tick 12): computed with
    // the switch on, seen by the base from 20 + 10 on
    for (Tick t = 0; t < 50; ++t)
      EXPECT_EQ(first[static_cast<std::size_t>(t)], t >= 30 ? 5.0 : -1.0) << "tick " << t << (threaded ? " threaded" : "");
  }
}

TEST_F(SequencerTest, WhatItReadsMustBeInItsGroupAndItActsOnlyDownwardFromTheBase) {
  g.add<Switch>("sw");
  g.create("Step", "step");
  make();
  phases({"a", "b"});
  seq().call("exit_when", {text("a"), text("step.out"), integer(0), text(">"), Value(0.5), Value(0.0), text("")});
  seq().call("set_bool", {text("b"), text("sw.on"), Value(true)});
  g.run(1);
  RateGroup& slow = g.add_group("slow", {.period = 10});
  g.assign(g.entity("step"), slow);
  std::string msg = error_of([&] { g.run(1); });
  EXPECT_THAT(msg, HasSubstr("seq (rate group 'base') reads step.out (rate group 'slow')"));
  EXPECT_THAT(msg, HasSubstr("through a boundary into 'base'"));
  // in a slow group, it may not act on the base group (nor read it)
  g.assign(g.entity("step"), g.base_group());
  g.assign(seq(), slow);
  g.assign(g.entity("step"), slow);
  msg = error_of([&] { g.run(1); });
  EXPECT_THAT(msg, HasSubstr("seq (rate group 'slow') acts on sw (rate group 'base')"));
  EXPECT_THAT(msg, HasSubstr("assign seq to 'base'"));
}

TEST_F(SequencerTest, APlugItPostsToASlowerGroupMustStayInsideThatGroup) {
  auto& sw = g.add<Switch>("sw");
  auto& src = g.add<TickSource>("src");
  make();
  phases({"a", "b"});
  seq().call("exit_after", {text("a"), Value(0.002), text("")});
  seq().call("plug", {text("b"), text("src.out"), text("sw.level")});
  RateGroup& slow = g.add_group("slow", {.period = 10});
  g.assign(sw, slow);
  const std::string msg = error_of([&] { g.run(1); });
  EXPECT_THAT(msg, HasSubstr("plugs src.out (rate group 'base')"));
  EXPECT_THAT(msg, HasSubstr("plug a boundary's output in 'slow'"));
  g.assign(src, slow);
  g.run(5);
  EXPECT_EQ(sw.level.source(), nullptr) << "posted at the commit of tick 1, applied at the group's tick 10";
  g.run(6);
  EXPECT_EQ(sw.level.source(), &src.out);
}

// ---- real time -----------------------------------------------------------------------------

// Two phases that alternate every 3 ticks, each entry with every action kind of the jump:
// bool and number parameters, a vector constant, a plug, an unplug, a command whose
// arguments are read from signals; 300 transitions allocate nothing.
TEST_F(SequencerTest, TransitionsAllocateNothing) {
  auto& sw = g.add<Switch>("sw");
  g.create("Constant", "c").set_parameter("value", vector({7, 8}));
  Entity& h = g.create("HermiteSegment", "h");
  h.call("segment", {vector({0, 0}), vector({0, 0}), vector({0, 0}), vector({0, 0}), Value(0.0), Value(1.0)});
  g.create("Integrator", "clock").set_parameter("initial", vector({0, 0}));
  g.set_constant(g.signal("clock.u"), vector({1, 2}));
  g.add_sink(sw.out);
  g.add_sink(g.signal("h.p"));
  g.add_sink(g.signal("clock.x"));
  make();
  phases({"a", "b"});
  seq().call("exit_after", {text("a"), Value(0.003), text("")});
  seq().call("exit_when", {text("b"), text("clock.x"), integer(-1), text(">"), Value(-1.0), Value(0.003), text("a")});
  seq().call("set_bool", {text("a"), text("sw.on"), Value(true)});
  seq().call("set_number", {text("a"), text("sw.level"), Value(1.0)});
  seq().call("plug", {text("a"), text("c.out"), text("sw.ref")});
  seq().call("set_bool", {text("b"), text("sw.on"), Value(false)});
  seq().call("unplug", {text("b"), text("sw.ref")});
  seq().call("set_vector", {text("b"), text("sw.ref"), vector({3, 4})});
  seq().call("set_from", {text("b"), text("sw.level"), text("seq.time")});
  seq().call("call", {text("b"), text("h"), text("segment_from")});
  seq().call("arg_signal", {text("clock.x")});
  for (const Value& v : {vector({0, 0}), vector({1, 1}), vector({0, 0})}) seq().call("arg_vector", {v});
  seq().call("arg_time", {Value(0.0)});
  seq().call("arg_time", {Value(0.01)});
  g.run(12);  // prepare() and the first transitions (buffers take their sizes)
  const long allocations = allocations_during([&] {
    for (int i = 0; i < 1800; ++i) g.step();
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(entered(0), 1812);  // 300 round trips of 6 ticks: a at 0, 6, ..., 1812
  EXPECT_EQ(entered(1), 1809);
  EXPECT_EQ(sw.out(g.now()), (VectorXd(3) << 1, 7, 8).finished());  // in a
  EXPECT_NEAR(std::get<VectorXd>(h.get_parameter("p0"))[1], 2 * 1.808, 1e-9);  // clock.x[1] at tick 1808
}

// What the header says is not free: a vector parameter is copied by the kernel's
// parameter setter (into a Value, and the old value kept in case the entity refuses),
// so a transition that sets one allocates; set the input the parameter feeds instead.
TEST_F(SequencerTest, ATransitionThatSetsAVectorParameterAllocates) {
  g.create("Constant", "c").set_parameter("value", vector({0, 0}));
  g.add_sink(g.signal("c.out"));
  make();
  phases({"a", "b"});
  seq().call("exit_after", {text("a"), Value(0.003), text("")});
  seq().call("exit_after", {text("b"), Value(0.003), text("a")});
  seq().call("set_vector", {text("b"), text("c.value"), vector({1, 2})});
  g.run(12);
  const long allocations = allocations_during([&] {
    for (int i = 0; i < 60; ++i) g.step();
  });
  EXPECT_GE(allocations, 10);  // ten entries of b
  EXPECT_EQ(vec(g, "c.out", g.now()), (VectorXd(2) << 1, 2).finished());
}

TEST_F(SequencerTest, SetFromRefusesASignalOfAnotherType) {
  g.add<Switch>("sw");
  make();
  phases({"a"});
  EXPECT_THAT(refusal("set_from", {text("a"), text("sw.level"), text("sw.out")}), HasSubstr("sw.level"));
}
