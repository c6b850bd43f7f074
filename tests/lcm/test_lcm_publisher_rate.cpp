// The publisher keeps up: 10 kHz for 10 s of graph time, paced in real time, one vector
// and one joint-state message per tick into a file:// log, drops nothing (counted, and
// every tick is in the file, in order). A fast run loses nothing either (the tick waits
// for the writer, counted as waits), and with overflow = "drop" what is dropped is
// counted exactly: sent + dropped = sampled ticks, in the commands and the `drops` signal.
#include "lcm_test_support.hpp"
#include "wire.hpp"

#include <lcm/eventlog.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>

using namespace sotvsa;
using namespace sotvsa::lcm;
using namespace sotvsa::lcm::test;

namespace {

struct PublishingGraph {
  Graph g;
  PatternSource& src = g.add<PatternSource>("src", 2, 3, 6);
  Entity& sine = g.create("Sine", "sine");
  Entity& pub = g.create("LcmPublisher", "pub");

  explicit PublishingGraph(const std::string& url) {
    sine.set_parameter("size", Value(std::int64_t{6}));
    pub.set_parameter("url", Value(url));
    pub.call("publish", {Value(std::string("sine.out")), Value(std::string("RATE_VEC"))});
    pub.call("publish_joint_state", {Value(std::string("src.a")), Value(std::string("src.b")),
                                     Value(std::string("src.c")), Value(std::string("src.d")),
                                     Value(std::string("RATE_STATE"))});
  }
};

// Events of a log file, and whether their ticks run 0, 0, 1, 1, 2, 2, ... (two channels).
std::pair<long, bool> read_log(const std::string& path, int per_tick) {
  lcm_eventlog_t* log = lcm_eventlog_create(path.c_str(), "r");
  if (!log) return {-1, false};
  long n = 0;
  bool in_order = true;
  while (lcm_eventlog_event_t* ev = lcm_eventlog_read_next_event(log)) {
    if (ev->datalen < 24 || tick_of(ev->data) != n / per_tick) in_order = false;
    lcm_eventlog_free_event(ev);
    ++n;
  }
  lcm_eventlog_destroy(log);
  return {n, in_order};
}

}  // namespace

TEST(PublisherRate, TenKilohertzForTenSecondsInRealTimeDropsNothing) {
  register_classes();
  const std::string path = temp_path("rate_rt", ".lcmlog");
  {
    PublishingGraph pg("file://" + path + "?mode=w");
    RunOptions rt;
    rt.realtime = true;
    const RunStats stats = pg.g.run(100000, rt);  // 10 s at dt = 1e-4
    std::printf("real-time run: %s\n", stats.summary().c_str());
    std::printf("publisher: sent %ld, dropped %ld, errors %ld\n", static_cast<long>(command_int(pg.pub, "sent")),
                static_cast<long>(command_int(pg.pub, "dropped")), static_cast<long>(command_int(pg.pub, "errors")));
    EXPECT_EQ(stats.ticks, 100000);
    EXPECT_EQ(command_int(pg.pub, "dropped"), 0);
    EXPECT_EQ(command_int(pg.pub, "errors"), 0);
    EXPECT_EQ(command_int(pg.pub, "sent"), 200000);
    EXPECT_EQ(std::get<std::int64_t>(pg.g.signal("pub.drops").value_at(pg.g.now())), 0);
  }  // the file provider is closed with the last publisher of its URL
  const auto [events, in_order] = read_log(path, 2);
  EXPECT_EQ(events, 200000);
  EXPECT_TRUE(in_order);
  std::remove(path.c_str());
}

TEST(PublisherRate, AFastRunWaitsForTheWriterAndLosesNothing) {
  register_classes();
  PublishingGraph pg("memq://");
  std::atomic<long> received{0};
  auto sub = LcmBus::open("memq://")->subscribe("RATE_.*", [&](const void*, unsigned, const char*) { ++received; });
  const RunStats stats = pg.g.run(100000);
  std::printf("fast run: %s; the tick waited %ld times for the writer\n", stats.summary().c_str(),
              static_cast<long>(command_int(pg.pub, "waits")));
  EXPECT_EQ(command_int(pg.pub, "dropped"), 0);
  EXPECT_EQ(command_int(pg.pub, "sent"), 200000);
  EXPECT_TRUE(wait_for([&] { return received.load() == 200000; })) << received.load();
}

TEST(PublisherRate, DropPolicyCountsExactlyWhatItDrops) {
  register_classes();
  const std::string path = temp_path("rate_drop", ".lcmlog");
  std::int64_t sent = 0, dropped = 0, drops_signal = 0;
  {
    PublishingGraph pg("file://" + path + "?mode=w");
    pg.pub.set_parameter("overflow", Value(std::string("drop")));
    pg.pub.set_parameter("capacity", Value(std::int64_t{16}));
    pg.g.run(20000);  // as fast as possible into a 16-row ring: the writer cannot keep up
    sent = command_int(pg.pub, "sent");
    dropped = command_int(pg.pub, "dropped");
    drops_signal = std::get<std::int64_t>(pg.g.signal("pub.drops").value_at(pg.g.now()));
  }
  std::printf("drop policy: sent %ld, dropped %ld of 20000 ticks\n", static_cast<long>(sent), static_cast<long>(dropped));
  EXPECT_GT(dropped, 0);
  EXPECT_EQ(sent / 2 + dropped, 20000);  // two messages per kept tick
  EXPECT_EQ(drops_signal, dropped);
  lcm_eventlog_t* log = lcm_eventlog_create(path.c_str(), "r");
  ASSERT_NE(log, nullptr);
  long events = 0;
  while (lcm_eventlog_event_t* ev = lcm_eventlog_read_next_event(log)) {
    lcm_eventlog_free_event(ev);
    ++events;
  }
  lcm_eventlog_destroy(log);
  EXPECT_EQ(events, sent);
  std::remove(path.c_str());
}
