// Round trips of every message type are exact (bit for bit):
//  - each generated type through encode/decode, with extreme values;
//  - vectors, matrices, joint references and joint state from an LcmPublisher through
//    memq:// into the matching subscribers, compared at the sender's tick;
//  - the graph status of a real-time run, decoded by a raw subscriber;
//  - an LcmLogger's file read back with LCM's eventlog API (timestamps are graph time),
//    then replayed by an LcmLogPlayer into the subscribers of a second graph.
#include "lcm_test_support.hpp"
#include "wire.hpp"

#include "sotvsa/graph_status_t.hpp"
#include "sotvsa/joint_references_t.hpp"
#include "sotvsa/joint_state_t.hpp"
#include "sotvsa/matrix_t.hpp"
#include "sotvsa/vector_t.hpp"

#include <lcm/eventlog.h>

#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <map>
#include <mutex>

using namespace sotvsa;
using namespace sotvsa::lcm;
using namespace sotvsa::lcm::test;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

template <class Msg>
Msg through_the_wire(const Msg& in) {
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(in.getEncodedSize()));
  EXPECT_EQ(in.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  EXPECT_TRUE(well_formed(kind_of(buf.data(), static_cast<std::uint32_t>(buf.size())), buf.data(),
                          static_cast<std::uint32_t>(buf.size())));
  Msg out{};
  EXPECT_EQ(out.decode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  return out;
}

const std::vector<double> kExtremes = {0.0,
                                       -0.0,
                                       1.0 / 3.0,
                                       -std::numeric_limits<double>::max(),
                                       std::numeric_limits<double>::denorm_min(),
                                       std::numeric_limits<double>::infinity(),
                                       -std::numeric_limits<double>::infinity(),
                                       std::numeric_limits<double>::quiet_NaN()};

void expect_same(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(same_bits(a[i], b[i])) << "element " << i;
}

}  // namespace

TEST(RoundTrip, EveryTypeSurvivesEncodeAndDecodeBitForBit) {
  constexpr std::int64_t big = std::numeric_limits<std::int64_t>::max();
  sotvsa::vector_t v{};
  v.utime = big;
  v.tick = -big;
  v.name = "knee.tau";
  v.data = kExtremes;
  v.n = static_cast<std::int32_t>(v.data.size());
  const auto v2 = through_the_wire(v);
  EXPECT_EQ(v2.utime, big);
  EXPECT_EQ(v2.tick, -big);
  EXPECT_EQ(v2.name, "knee.tau");
  expect_same(v2.data, v.data);

  sotvsa::matrix_t m{};
  m.tick = 7;
  m.name = "m";
  m.rows = 2;
  m.cols = 4;
  m.data = kExtremes;
  m.n = 8;
  const auto m2 = through_the_wire(m);
  EXPECT_EQ(m2.rows, 2);
  EXPECT_EQ(m2.cols, 4);
  expect_same(m2.data, m.data);

  sotvsa::joint_references_t r{};
  r.tick = 3;
  r.n = 8;
  r.tau_ref = kExtremes;
  r.stiffness_ref = std::vector<double>(kExtremes.rbegin(), kExtremes.rend());
  const auto r2 = through_the_wire(r);
  expect_same(r2.tau_ref, r.tau_ref);
  expect_same(r2.stiffness_ref, r.stiffness_ref);

  sotvsa::joint_state_t s{};
  s.n = 8;
  s.q = s.tau = kExtremes;
  s.dq = s.stiffness = r.stiffness_ref;
  const auto s2 = through_the_wire(s);
  expect_same(s2.q, s.q);
  expect_same(s2.dq, s.dq);
  expect_same(s2.tau, s.tau);
  expect_same(s2.stiffness, s.stiffness);

  sotvsa::graph_status_t g{};
  g.tick = 10000;
  g.graph = "pub";
  g.rate_hz = 9999.5;
  g.deadline_misses = big;
  g.dropped = 1;
  g.errors = 2;
  const auto g2 = through_the_wire(g);
  EXPECT_EQ(g2.graph, "pub");
  EXPECT_TRUE(same_bits(g2.rate_hz, 9999.5));
  EXPECT_EQ(g2.deadline_misses, big);
  EXPECT_EQ(g2.dropped, 1);
  EXPECT_EQ(g2.errors, 2);

  sotvsa::vector_t empty{};
  empty.name = "";
  EXPECT_TRUE(through_the_wire(empty).data.empty());
}

namespace {

// One graph publishing a Sine(5), a 2x3 matrix, joint references and joint state on
// memq://, and the four subscribers fed by them, in the same graph.
struct Loop {
  Graph g;
  PatternSource& src = g.add<PatternSource>("src");
  Entity& sine = g.create("Sine", "sine");
  Entity& pub = g.create("LcmPublisher", "pub");
  Entity& vec = g.create("LcmSubscriber", "vec");
  Entity& mat = g.create("LcmMatrixSubscriber", "mat");
  Entity& ref = g.create("LcmJointReferencesSubscriber", "ref");
  Entity& st = g.create("LcmJointStateSubscriber", "st");

  explicit Loop(const std::string& prefix) {
    sine.set_parameter("size", Value(std::int64_t{5}));
    sine.set_parameter("frequency", Value(3.3));
    sine.set_parameter("amplitude", Value(1.7e3));
    pub.set_parameter("url", Value(std::string("memq://")));
    pub.call("publish", {Value(std::string("sine.out")), Value(prefix + "VEC")});
    pub.call("publish", {Value(std::string("src.m")), Value(prefix + "MAT")});
    pub.call("publish_joint_references", {Value(std::string("src.a")), Value(std::string("src.b")), Value(prefix + "REF")});
    pub.call("publish_joint_state", {Value(std::string("src.a")), Value(std::string("src.b")),
                                     Value(std::string("src.c")), Value(std::string("src.d")), Value(prefix + "STATE")});
    configure_subscribers(prefix, "memq://");
  }
  void configure_subscribers(const std::string& prefix, const std::string& url) {
    for (Entity* e : {&vec, &mat, &ref, &st}) e->set_parameter("url", Value(url));
    vec.set_parameter("channel", Value(prefix + "VEC"));
    vec.set_parameter("size", Value(std::int64_t{5}));
    mat.set_parameter("channel", Value(prefix + "MAT"));
    mat.set_parameter("rows", Value(std::int64_t{2}));
    mat.set_parameter("cols", Value(std::int64_t{3}));
    ref.set_parameter("channel", Value(prefix + "REF"));
    ref.set_parameter("joints", Value(std::int64_t{4}));
    st.set_parameter("channel", Value(prefix + "STATE"));
    st.set_parameter("joints", Value(std::int64_t{4}));
    for (const char* s : {"vec.out", "mat.out", "ref.tau_ref", "ref.stiffness_ref", "st.q", "st.dq", "st.tau",
                          "st.stiffness"})
      g.add_sink(g.signal(s));
  }
};

template <class V>
std::vector<double> flat(const V& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

std::vector<double> joint_pattern(Tick t, double salt) {
  std::vector<double> v(4);
  for (Eigen::Index i = 0; i < 4; ++i) v[static_cast<std::size_t>(i)] = pattern(t, i, salt);
  return v;
}

// Checks every subscriber output at tick t against what was sent at its source tick;
// returns how many subscribers had data.
int check_tick(Graph& g, Tick t, Entity* sine_for_expected) {
  int with_data = 0;
  auto source_tick = [&](const char* e) { return std::get<std::int64_t>(g.signal(std::string(e) + ".source_tick").value_at(t)); };
  if (Tick s = source_tick("vec"); s >= 0) {
    ++with_data;
    const auto got = flat(std::get<Eigen::VectorXd>(g.signal("vec.out").value_at(t)));
    if (sine_for_expected) {
      const auto want = flat(std::get<Eigen::VectorXd>(g.signal("sine.out").value_at(s)));
      expect_same(got, want);
    }
  }
  if (Tick s = source_tick("mat"); s >= 0) {
    ++with_data;
    const auto m = std::get<Eigen::MatrixXd>(g.signal("mat.out").value_at(t));
    EXPECT_EQ(m.rows(), 2);
    std::vector<double> want(6);
    for (Eigen::Index i = 0; i < 6; ++i) want[static_cast<std::size_t>(i)] = pattern(s, i, 0.1);
    expect_same(flat(m), want);
  }
  if (Tick s = source_tick("ref"); s >= 0) {
    ++with_data;
    expect_same(flat(std::get<Eigen::VectorXd>(g.signal("ref.tau_ref").value_at(t))), joint_pattern(s, 1));
    expect_same(flat(std::get<Eigen::VectorXd>(g.signal("ref.stiffness_ref").value_at(t))), joint_pattern(s, 2));
  }
  if (Tick s = source_tick("st"); s >= 0) {
    ++with_data;
    const char* fields[] = {"st.q", "st.dq", "st.tau", "st.stiffness"};
    for (int k = 0; k < 4; ++k)
      expect_same(flat(std::get<Eigen::VectorXd>(g.signal(fields[k]).value_at(t))), joint_pattern(s, k + 1.0));
  }
  return with_data;
}

}  // namespace

TEST(RoundTrip, PublishedSignalsReachTheSubscribersBitForBit) {
  register_classes();
  Loop loop("RT1_");
  Graph& g = loop.g;
  g.prepare();
  int compared = 0;
  for (int i = 0; i < 1000; ++i) {
    const Tick t = g.now();
    g.step();
    compared += check_tick(g, t, &loop.sine);
    std::this_thread::sleep_for(std::chrono::microseconds(50));  // let messages arrive while ticking
  }
  g.run(0);  // finish_run: everything sampled is sent
  EXPECT_EQ(command_int(loop.pub, "sent"), 4 * 1000);
  EXPECT_EQ(command_int(loop.pub, "dropped"), 0);
  for (Entity* e : {&loop.vec, &loop.mat, &loop.ref, &loop.st}) {
    EXPECT_TRUE(wait_for([&] { return command_int(*e, "accepted") == 1000; })) << e->name() << " accepted "
                                                                                 << command_int(*e, "accepted");
    EXPECT_EQ(std::get<std::int64_t>(g.signal(e->name() + ".rejected").value_at(g.now())), 0);
  }
  EXPECT_GT(compared, 4 * 500) << "too few ticks had data to compare";
}

TEST(RoundTrip, GraphStatusOfARealTimeRunDecodes) {
  register_classes();
  Graph g;
  Entity& pub = g.create("LcmPublisher", "pub");
  pub.set_parameter("url", Value(std::string("memq://")));
  pub.set_parameter("status_divisor", Value(std::int64_t{100}));
  pub.call("publish_status", {Value(std::string("RT_STATUS"))});
  std::mutex m;
  std::vector<sotvsa::graph_status_t> got;
  auto bus = LcmBus::open("memq://");
  auto sub = bus->subscribe("RT_STATUS", [&](const void* d, unsigned n, const char*) {
    sotvsa::graph_status_t s{};
    ASSERT_GE(s.decode(d, 0, static_cast<int>(n)), 0);
    std::lock_guard<std::mutex> lock(m);
    got.push_back(s);
  });
  RunOptions rt;
  rt.realtime = true;
  g.run(1000, rt);
  ASSERT_TRUE(wait_for([&] {
    std::lock_guard<std::mutex> lock(m);
    return got.size() == 10;
  }));
  std::lock_guard<std::mutex> lock(m);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].tick, static_cast<std::int64_t>(100 * i));
    EXPECT_EQ(got[i].utime, static_cast<std::int64_t>(100 * i) * 100);  // graph time [us] at dt = 1e-4
    EXPECT_EQ(got[i].graph, "pub");
    EXPECT_EQ(got[i].dropped, 0);
    EXPECT_EQ(got[i].errors, 0);
    if (i == 0) EXPECT_EQ(got[i].rate_hz, 0.0);  // no previous status to measure from
    // Paced at 10 kHz; a loaded machine catches up late ticks, hence the wide band.
    else EXPECT_TRUE(got[i].rate_hz > 2e3 && got[i].rate_hz < 1e6) << got[i].rate_hz;
  }
}

TEST(RoundTrip, LoggerFileReadsBackAndReplaysIntoAnotherGraph) {
  register_classes();
  const std::string log_path = temp_path("roundtrip", ".lcmlog");
  constexpr int kTicks = 500;
  {
    Loop loop("RT2_");  // its publisher and subscribers are unused here; the logger records
    Entity& logger = loop.g.create("LcmLogger", "logger");
    logger.call("record", {Value(std::string("sine.out")), Value(std::string("RT2_VEC"))});
    logger.call("record", {Value(std::string("src.m")), Value(std::string("RT2_MAT"))});
    logger.call("record_joint_references",
                {Value(std::string("src.a")), Value(std::string("src.b")), Value(std::string("RT2_REF"))});
    logger.call("record_joint_state", {Value(std::string("src.a")), Value(std::string("src.b")),
                                       Value(std::string("src.c")), Value(std::string("src.d")),
                                       Value(std::string("RT2_STATE"))});
    logger.call("open", {Value(log_path)});
    loop.g.remove("pub");
    loop.g.run(kTicks);
    EXPECT_EQ(command_int(logger, "sent"), 4 * kTicks);
    logger.call("close", {});
  }
  // Read back with LCM's own reader: every event, in order, stamped with graph time.
  lcm_eventlog_t* log = lcm_eventlog_create(log_path.c_str(), "r");
  ASSERT_NE(log, nullptr);
  int events = 0;
  while (lcm_eventlog_event_t* ev = lcm_eventlog_read_next_event(log)) {
    const Tick t = events / 4;
    EXPECT_EQ(ev->timestamp, t * 100);
    EXPECT_EQ(tick_of(ev->data), t);
    if (events % 4 == 1) {
      sotvsa::matrix_t mm{};
      ASSERT_GE(mm.decode(ev->data, 0, ev->datalen), 0);
      EXPECT_EQ(std::string(ev->channel), "RT2_MAT");
      for (Eigen::Index i = 0; i < 6; ++i) EXPECT_TRUE(same_bits(mm.data[static_cast<std::size_t>(i)], pattern(t, i, 0.1)));
    }
    lcm_eventlog_free_event(ev);
    ++events;
  }
  lcm_eventlog_destroy(log);
  EXPECT_EQ(events, 4 * kTicks);

  // Replay into subscribers of a second graph (on another memq channel set).
  Graph g;
  g.add<PatternSource>("src");
  Entity& sine = g.create("Sine", "sine");
  sine.set_parameter("size", Value(std::int64_t{5}));
  sine.set_parameter("frequency", Value(3.3));
  sine.set_parameter("amplitude", Value(1.7e3));
  Entity& player = g.create("LcmLogPlayer", "player");
  player.set_parameter("file", Value(log_path));
  player.set_parameter("url", Value(std::string("memq://")));
  Entity& vec = g.create("LcmSubscriber", "vec");
  Entity& mat = g.create("LcmMatrixSubscriber", "mat");
  Entity& ref = g.create("LcmJointReferencesSubscriber", "ref");
  Entity& st = g.create("LcmJointStateSubscriber", "st");
  // Configured as in the live loop.
  struct Cfg {
    Entity* e;
    const char* channel;
    std::vector<std::pair<const char*, std::int64_t>> sizes;
  };
  for (const Cfg& c : {Cfg{&vec, "RT2_VEC", {{"size", 5}}}, Cfg{&mat, "RT2_MAT", {{"rows", 2}, {"cols", 3}}},
                       Cfg{&ref, "RT2_REF", {{"joints", 4}}}, Cfg{&st, "RT2_STATE", {{"joints", 4}}}}) {
    c.e->set_parameter("url", Value(std::string("memq://")));
    c.e->set_parameter("channel", Value(std::string(c.channel)));
    for (const auto& [k, v] : c.sizes) c.e->set_parameter(k, Value(v));
  }
  for (const char* s : {"vec.out", "mat.out", "ref.tau_ref", "st.q"}) g.add_sink(g.signal(s));
  g.prepare();
  int compared = 0;
  for (int i = 0; i < kTicks + 50; ++i) {
    const Tick t = g.now();
    g.step();
    compared += check_tick(g, t, &sine);
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  g.run(0);
  EXPECT_EQ(command_int(player, "played"), 4 * kTicks);
  for (Entity* e : {&vec, &mat, &ref, &st})
    EXPECT_TRUE(wait_for([&] { return command_int(*e, "accepted") == kTicks; }))
        << e->name() << " accepted " << command_int(*e, "accepted");
  EXPECT_GT(compared, 4 * kTicks / 2);
  std::remove(log_path.c_str());
}
