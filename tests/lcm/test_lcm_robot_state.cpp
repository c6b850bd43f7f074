// sotvsa.robot_state_t, the whole-body state the two-process deployment sends from the
// robot to the controller (q with a free-floating root, v, contact points, foot wrenches):
// published and received over memq:// with every value intact, sizes of its own per
// field; and its subscriber's checks: a message of other sizes, a non-unit quaternion,
// non-finite or out-of-bounds values, a length that does not fit the bytes, are counted by
// reason and ignored, keeping the last good state.
#include "lcm_test_support.hpp"

#include "sotvsa/robot_state_t.hpp"

#include <gtest/gtest.h>

#include <limits>

using namespace sotvsa;
using namespace sotvsa::lcm;
using namespace sotvsa::lcm::test;

namespace {

constexpr Eigen::Index kJoints = 3, kNq = 7 + kJoints, kNv = 6 + kJoints, kNc = 8, kNw = 12;

// A free-floating robot's state as a function of the tick: a unit quaternion turning
// about a tilted axis, every other value a pattern (pattern() of lcm_test_support.hpp).
class StateSource final : public Entity {
public:
  StateSource(Graph& g, std::string name) : Entity(g, std::move(name), "StateSource", "test robot state") {
    for (OutputBase* o : {static_cast<OutputBase*>(&q), static_cast<OutputBase*>(&v), static_cast<OutputBase*>(&c),
                          static_cast<OutputBase*>(&w)}) {
      o->depends_on({});
      o->set_time_dependent(true);
    }
  }
  static Eigen::VectorXd q_at(Tick t) {
    Eigen::VectorXd y(kNq);
    for (Eigen::Index i = 0; i < 3; ++i) y[i] = pattern(t, i, 0.5);
    const double a = 0.002 * static_cast<double>(t);
    const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
    y.segment<3>(3) = std::sin(a / 2) * axis;
    y[6] = std::cos(a / 2);
    for (Eigen::Index i = 7; i < kNq; ++i) y[i] = pattern(t, i, 0.6);
    return y;
  }
  static Eigen::VectorXd fill(Tick t, Eigen::Index n, double salt) {
    Eigen::VectorXd y(n);
    for (Eigen::Index i = 0; i < n; ++i) y[i] = pattern(t, i, salt);
    return y;
  }
  Output<Eigen::VectorXd>& q = add_output<Eigen::VectorXd>("q", "q", [](Eigen::VectorXd& y, Tick t) { y = q_at(t); });
  Output<Eigen::VectorXd>& v =
      add_output<Eigen::VectorXd>("v", "v", [](Eigen::VectorXd& y, Tick t) { y = fill(t, kNv, 0.7); });
  Output<Eigen::VectorXd>& c = add_output<Eigen::VectorXd>("c", "contact", [](Eigen::VectorXd& y, Tick t) {
    y.resize(kNc);
    for (Eigen::Index i = 0; i < kNc; ++i) y[i] = (t + i) % 3 == 0 ? 1.0 : 0.0;
  });
  Output<Eigen::VectorXd>& w =
      add_output<Eigen::VectorXd>("w", "wrench", [](Eigen::VectorXd& y, Tick t) { y = fill(t, kNw, 0.8); });
};

void configure(Entity& sub, const std::string& channel) {
  sub.set_parameter("url", Value(std::string("memq://")));
  sub.set_parameter("channel", Value(channel));
  sub.set_parameter("nq", Value(std::int64_t{kNq}));
  sub.set_parameter("nv", Value(std::int64_t{kNv}));
  sub.set_parameter("contacts", Value(std::int64_t{kNc}));
  sub.set_parameter("wrenches", Value(std::int64_t{kNw}));
}

Eigen::VectorXd vec(Graph& g, const std::string& s, Tick t) { return std::get<Eigen::VectorXd>(g.signal(s).value_at(t)); }

template <class Msg>
std::vector<std::uint8_t> encode(const Msg& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

sotvsa::robot_state_t good_state(Tick t) {
  sotvsa::robot_state_t m{};
  m.tick = t;
  m.nq = kNq, m.nv = kNv, m.nc = kNc, m.nw = kNw;
  const Eigen::VectorXd q = StateSource::q_at(t);
  m.q.assign(q.data(), q.data() + q.size());
  m.v.assign(static_cast<std::size_t>(kNv), 0.5);
  m.contact.assign(static_cast<std::size_t>(kNc), 1.0);
  m.foot_wrench.assign(static_cast<std::size_t>(kNw), 100.0);
  return m;
}

}  // namespace

TEST(RobotState, PublishedAndReceivedWithEveryValueIntact) {
  register_classes();
  Graph g;
  g.add<StateSource>("src");
  Entity& pub = g.create("LcmPublisher", "pub");
  Entity& sub = g.create("LcmRobotStateSubscriber", "sub");
  pub.set_parameter("url", Value(std::string("memq://")));
  pub.call("publish_robot_state", {Value(std::string("src.q")), Value(std::string("src.v")),
                                   Value(std::string("src.c")), Value(std::string("src.w")),
                                   Value(std::string("RS_ROUNDTRIP"))});
  configure(sub, "RS_ROUNDTRIP");
  for (const char* s : {"sub.q", "sub.v", "sub.contact", "sub.foot_wrench"}) g.add_sink(g.signal(s));
  g.prepare();
  // Every tick with data shows exactly what was sent at its source tick.
  int checked = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(10.0 * kSanitizerPatience);
  while (checked < 200 && std::chrono::steady_clock::now() < until) {
    const Tick t = g.now();
    g.step();
    std::this_thread::sleep_for(std::chrono::microseconds(100));  // let messages arrive while ticking
    const Tick s = std::get<std::int64_t>(g.signal("sub.source_tick").value_at(t));
    if (s < 0) continue;
    ++checked;
    EXPECT_EQ(vec(g, "sub.q", t), StateSource::q_at(s)) << "tick " << t;
    EXPECT_EQ(vec(g, "sub.v", t), StateSource::fill(s, kNv, 0.7));
    EXPECT_EQ(vec(g, "sub.foot_wrench", t), StateSource::fill(s, kNw, 0.8));
    const Eigen::VectorXd c = vec(g, "sub.contact", t);
    ASSERT_EQ(c.size(), kNc);
    for (Eigen::Index i = 0; i < kNc; ++i) EXPECT_EQ(c[i], (s + i) % 3 == 0 ? 1.0 : 0.0);
  }
  EXPECT_EQ(command_int(sub, "rejected_values") + command_int(sub, "rejected_malformed") +
                command_int(sub, "rejected_type"),
            0)
      << std::get<std::string>(*sub.call("last_rejection", {}));
  EXPECT_EQ(checked, 200) << "sent " << command_int(pub, "sent") << ", accepted " << command_int(sub, "accepted");
}

TEST(RobotState, BadStatesAreCountedByReasonAndTheLastGoodOneKept) {
  register_classes();
  Graph g;
  Entity& sub = g.create("LcmRobotStateSubscriber", "sub");
  configure(sub, "RS_VALIDATION");
  sub.set_parameter("timeout", Value(std::int64_t{1000000}));  // not about the watchdog
  Eigen::VectorXd lower = Eigen::VectorXd::Constant(kNq + kNv + kNc + kNw, -1e3);
  Eigen::VectorXd upper = -lower;
  sub.set_parameter("lower", Value(lower));
  sub.set_parameter("upper", Value(upper));
  g.add_sink(g.signal("sub.q"));
  g.prepare();
  auto bus = LcmBus::open("memq://");
  auto send = [&](const std::vector<std::uint8_t>& b) {
    ASSERT_TRUE(bus->publish("RS_VALIDATION", b.data(), static_cast<unsigned>(b.size())));
  };
  auto n = [&](const char* c) { return command_int(sub, c); };
  auto q_now = [&] {
    g.step();
    return vec(g, "sub.q", g.now() - 1);
  };

  send(encode(good_state(7)));
  ASSERT_TRUE(wait_for([&] { return n("accepted") == 1; }));
  EXPECT_EQ(q_now(), StateSource::q_at(7));

  // Other sizes: nq, nv, contact points, wrench values.
  for (int field = 0; field < 4; ++field) {
    auto m = good_state(8);
    if (field == 0) m.nq += 1, m.q.push_back(0);
    if (field == 1) m.nv -= 1, m.v.pop_back();
    if (field == 2) m.nc = 4, m.contact.resize(4);
    if (field == 3) m.nw = 6, m.foot_wrench.resize(6);
    send(encode(m));
  }
  // A quaternion of norm 1.1; a NaN velocity; a wrench out of bounds.
  auto m = good_state(9);
  for (int i = 3; i < 7; ++i) m.q[static_cast<std::size_t>(i)] *= 1.1;
  send(encode(m));
  m = good_state(9);
  m.v[2] = std::numeric_limits<double>::quiet_NaN();
  send(encode(m));
  m = good_state(9);
  m.foot_wrench[5] = 2e3;
  send(encode(m));
  ASSERT_TRUE(wait_for([&] { return n("rejected_values") == 7; })) << n("rejected_values");
  // Lengths that do not fit the bytes: truncated, nv patched to 2^31 - 1, one byte more.
  const auto good = encode(good_state(10));
  send(std::vector<std::uint8_t>(good.begin(), good.end() - 9));
  auto corrupt = good;
  const std::size_t nv_at = 8 + 8 + 8 + 4;  // hash, utime, tick, nq
  corrupt[nv_at] = 0x7f, corrupt[nv_at + 1] = corrupt[nv_at + 2] = corrupt[nv_at + 3] = 0xff;
  send(corrupt);
  auto longer = good;
  longer.push_back(0);
  send(longer);
  ASSERT_TRUE(wait_for([&] { return n("rejected_malformed") == 3; })) << n("rejected_malformed");
  EXPECT_EQ(n("accepted"), 1);
  EXPECT_EQ(n("rejected_type"), 0);
  EXPECT_EQ(q_now(), StateSource::q_at(7));  // the last good state

  // The reasons say what was wrong.
  m = good_state(11);
  for (int i = 3; i < 7; ++i) m.q[static_cast<std::size_t>(i)] *= 0.5;
  send(encode(m));
  ASSERT_TRUE(wait_for([&] { return n("rejected_values") == 8; }));
  EXPECT_NE(std::get<std::string>(*sub.call("last_rejection", {})).find("quaternion"), std::string::npos);
  m = good_state(12);
  m.nq += 1, m.q.push_back(0);
  send(encode(m));
  ASSERT_TRUE(wait_for([&] { return n("rejected_values") == 9; }));
  EXPECT_NE(std::get<std::string>(*sub.call("last_rejection", {})).find("nq = 11"), std::string::npos);

  send(good);  // a good one after all that is taken
  ASSERT_TRUE(wait_for([&] { return n("accepted") == 2; }));
  EXPECT_EQ(q_now(), StateSource::q_at(10));
}
