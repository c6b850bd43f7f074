// The entity helpers for what every entity repeats: typed commands (the kernel unpacks
// the arguments), a state output in one call, a computation several outputs share and
// the outputs that copy its results.
#include "test_entities.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

using namespace sotvsa;
using namespace sotvsa::test;
using Eigen::VectorXd;
using testing::HasSubstr;

namespace {

// Every helper once: `scale(k, tag)` a typed command with a result, `clear()` one without
// arguments, `x` a state output (an accumulator of u), `sum` and `mean` two outputs of
// one shared computation over u (`sum` a copy of its result, add_output_of).
class Helpers final : public Entity {
public:
  Helpers(Graph& g, std::string name) : Entity(g, std::move(name), "Helpers") {
    add_typed_command("scale", "multiply the state by k; returns the tag repeated k times",
                      {{"k", "the factor"}, {"tag", "a word"}}, [this](std::int64_t k, const std::string& tag) {
                        state_ *= static_cast<double>(k);
                        touch_parameters();
                        std::string out;
                        for (std::int64_t i = 0; i < k; ++i) out += tag;
                        return out;
                      });
    add_typed_command("offset", "add v to the state (no result)", {{"v", "a vector of the state's size"}},
                      [this](const VectorXd& v) {
                        if (v.size() != state_.size()) throw Error("v has the wrong size", this->name());
                        state_ += v;
                        touch_parameters();
                      });
    add_typed_command("clear", "zero the state", [this] {
      state_.setZero();
      touch_parameters();
    });
  }
  void sample(Tick t) override { next_ = state_ + u_(t); }
  void commit(Tick) override { state_ = next_; }

  VectorXd state_ = VectorXd::Zero(2), next_ = VectorXd::Zero(2);
  double sum_value_ = 0;

  Input<VectorXd>& u_ = add_input<VectorXd>("u", "input");
  Output<VectorXd>& x_ = add_state_output<VectorXd>("x", "the sum of u over the past ticks",
                                                    [this](VectorXd& x, Tick) { x = state_; });
  Output<std::int64_t>& shared_ = add_shared_computation("shared", "sums u once for sum and mean", [this](Tick t) {
    sum_value_ = u_(t).sum();
  });
  Output<double>& sum_ = add_output_of(shared_, "sum", "sum of u", sum_value_);
  Output<double>& mean_ = add_output<double>("mean", "mean of u", [this](double& m, Tick t) {
    shared_(t);
    m = sum_value_ / static_cast<double>(u_(t).size());
  });
};

}  // namespace

class HelperEntities : public testing::Test {
protected:
  void SetUp() override { load_std(); }
};

TEST_F(HelperEntities, TypedCommandsDeclareTheirArgumentsAndUnpackThem) {
  Graph g;
  auto& h = g.add<Helpers>("h");
  const Command* scale = h.find_command("scale");
  ASSERT_NE(scale, nullptr);
  EXPECT_EQ(scale->signature(), "scale(k: int, tag: string)");
  EXPECT_EQ(scale->args[0].doc, "the factor");
  EXPECT_EQ(h.find_command("clear")->signature(), "clear()");
  h.state_ << 1.0, 2.0;
  // A double that is an integer converts to the declared int, as for any command.
  const auto out = h.call("scale", {Value(3.0), Value(std::string("ab"))});
  ASSERT_TRUE(out.has_value());
  EXPECT_EQ(std::get<std::string>(*out), "ababab");
  EXPECT_EQ(h.state_, Eigen::Vector2d(3.0, 6.0));
  EXPECT_FALSE(h.call("offset", {Value(VectorXd(Eigen::Vector2d(1.0, 1.0)))}).has_value());
  EXPECT_EQ(h.state_, Eigen::Vector2d(4.0, 7.0));
  h.call("clear", {});
  EXPECT_EQ(h.state_, Eigen::Vector2d::Zero());
  // The kernel's checks before fn: a wrong type names the argument and its doc.
  const std::string msg = error_of([&] { h.call("scale", {Value(std::string("x")), Value(std::string("ab"))}); });
  EXPECT_THAT(msg, HasSubstr("argument 1 'k' of scale must be an int"));
  EXPECT_THAT(error_of([&] { h.call("scale", {Value(2.0)}); }), HasSubstr("missing tag"));
  EXPECT_THAT(error_of([&] { h.call("offset", {Value(VectorXd(Eigen::Vector3d::Zero()))}); }),
              HasSubstr("wrong size"));
}

TEST_F(HelperEntities, AStateOutputReadsNoInputSoFeedbackThroughItIsNoCycle) {
  Graph g;
  auto& h = g.add<Helpers>("h");
  // x feeds u through a constant offset: x(t+1) = x(t) + (x(t) + 1) doubles plus one.
  g.create("Sum", "plus_one");
  g.set_constant(g.signal("plus_one.b"), Value(VectorXd(Eigen::Vector2d(1.0, 1.0))));
  g.plug("h.x", "plus_one.a");
  g.plug("plus_one.out", "h.u");  // a cycle but for the state output
  g.add_sink(g.signal("h.x"));
  g.run(4);
  // x: 0, 1, 3, 7, 15 (x(t+1) = 2 x(t) + 1)
  EXPECT_EQ(vec(g, "h.x", 4), Eigen::Vector2d(15.0, 15.0));
  EXPECT_TRUE(h.stateful());
}

TEST_F(HelperEntities, ASharedComputationRunsOnceForTheOutputsThatReadIt) {
  Graph g;
  g.add<Helpers>("h");
  Entity& c = g.create("Constant", "c");
  c.set_parameter("value", Value(VectorXd(Eigen::Vector3d(1.0, 2.0, 6.0))));
  g.plug("c.out", "h.u");
  auto& sum = output<double>(g, "h.sum");
  auto& mean = output<double>(g, "h.mean");
  auto& shared = output<std::int64_t>(g, "h.shared");
  EXPECT_EQ(sum(0), 9.0);
  EXPECT_EQ(mean(0), 3.0);
  EXPECT_EQ(shared(0), 1);  // one run for both
  EXPECT_EQ(sum(5), 9.0);
  EXPECT_EQ(mean(5), 3.0);
  EXPECT_EQ(shared(5), 1);  // nothing it reads changed: not run again
  c.set_parameter("value", Value(VectorXd(Eigen::Vector3d(3.0, 3.0, 3.0))));
  EXPECT_EQ(mean(6), 3.0);
  EXPECT_EQ(sum(6), 9.0);
  EXPECT_EQ(shared(6), 2);  // its input changed: once more, for both again
}

namespace {

// A shared computation of the tick and of u only (declared after its outputs were made, as
// an entity's constructor body does): `t` and `c` copy its results, `u_sum` a member of
// another type (a fixed-size vector as a vector signal). w is read by no one.
class Copies final : public Entity {
public:
  Copies(Graph& g, std::string name) : Entity(g, std::move(name), "Copies") {
    shared_.depends_on({&u_});
    shared_.set_time_dependent(true);
  }
  std::int64_t tick_ = -1;
  Eigen::Vector2d u_sum_ = Eigen::Vector2d::Zero();
  double c_value_ = 0;

  Input<VectorXd>& u_ = add_input<VectorXd>("u", "input (2)");
  Input<double>& w_ = add_input<double>("w", "an input the shared computation does not read");
  Output<std::int64_t>& shared_ = add_shared_computation("shared", "t, u's sum so far and 2 t", [this](Tick t) {
    tick_ = t;
    u_sum_ += u_(t);
    c_value_ = 2.0 * static_cast<double>(t);
  });
  Output<std::int64_t>& t_ = add_output_of(shared_, "t", "the tick of the last run", tick_);
  Output<double>& c_ = add_output_of(shared_, "c", "2 t", c_value_);
  Output<VectorXd>& u_sum_out_ = add_output_of(shared_, "u_sum", "u summed over the runs", u_sum_);
};

// Tries to copy a result of another entity's computation.
class Borrower final : public Entity {
public:
  Borrower(Graph& g, std::string name, Copies& other) : Entity(g, std::move(name), "Borrower") {
    add_output_of(other.shared_, "t", "the other's tick", other.tick_);
  }
};

}  // namespace

TEST_F(HelperEntities, OutputsOfASharedComputationRunItOnceATickAndCopyThatTicksResult) {
  Graph g;
  auto& e = g.add<Copies>("e");
  g.set_constant(g.signal("e.u"), Value(VectorXd(Eigen::Vector2d(1.0, 3.0))));
  g.set_constant(g.signal("e.w"), Value(0.5));
  // Read in every order: whichever output comes first runs the computation for the tick,
  // the others copy what that run left (not the tick before's).
  for (Tick t = 0; t < 6; ++t) {
    if (t % 2 == 0) {
      EXPECT_EQ(e.t_(t), t);
      EXPECT_EQ(e.c_(t), 2.0 * static_cast<double>(t));
    } else {
      EXPECT_EQ(e.c_(t), 2.0 * static_cast<double>(t));
      EXPECT_EQ(e.t_(t), t);
    }
    const double runs = static_cast<double>(t + 1);
    EXPECT_EQ(e.u_sum_out_(t), Eigen::Vector2d(runs, 3.0 * runs)) << "tick " << t;
    EXPECT_EQ(e.shared_(t), t + 1) << "one run a tick for the three outputs";
  }
  // Read again at the same tick: no run, the same values.
  EXPECT_EQ(e.t_(5), 5);
  EXPECT_EQ(e.shared_(5), 6);
}

TEST_F(HelperEntities, OutputsOfASharedComputationTakeItsDependencies) {
  Graph g;
  auto& e = g.add<Copies>("e");
  // Declared on the computation after the outputs were made, taken by them all the same.
  for (OutputBase* o : std::initializer_list<OutputBase*>{&e.t_, &e.c_, &e.u_sum_out_}) {
    EXPECT_EQ(o->dependencies(), std::vector<InputBase*>{&e.u_}) << o->path();
    EXPECT_TRUE(o->time_dependent()) << o->path();
  }
  g.set_constant(g.signal("e.u"), Value(VectorXd(Eigen::Vector2d(1.0, 1.0))));
  g.set_constant(g.signal("e.w"), Value(0.5));
  EXPECT_EQ(e.c_(3), 6.0);
  const std::uint64_t serial = e.c_.serial();
  // w is no dependency: setting it recomputes nothing at the same tick.
  g.set_constant(g.signal("e.w"), Value(1.5));
  EXPECT_EQ(e.c_(3), 6.0);
  EXPECT_EQ(e.c_.serial(), serial);
  EXPECT_EQ(e.shared_(3), 1);
  // u is: the computation runs again at the same tick, and the outputs copy its result.
  g.set_constant(g.signal("e.u"), Value(VectorXd(Eigen::Vector2d(2.0, 2.0))));
  EXPECT_EQ(e.u_sum_out_(3), Eigen::Vector2d(3.0, 3.0));
  EXPECT_EQ(e.shared_(3), 2);
  // Their own declarations would contradict the computation's: refused, naming it.
  EXPECT_THAT(error_of([&] { e.t_.depends_on({}); }), HasSubstr("e.t copies a result of e.shared"));
  EXPECT_THAT(error_of([&] { e.c_.set_time_dependent(false); }), HasSubstr("declare them on e.shared"));
  EXPECT_THAT(error_of([&] { g.add<Borrower>("b", e); }),
              HasSubstr("only of its own entity's shared computation, not of e.shared"));
}
