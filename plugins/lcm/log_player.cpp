// LcmLogPlayer: replays an LCM log file onto a bus in step with the graph's clock, so a
// recorded run feeds the subscribers of a graph (or lcm-spy) again.
//
// The log is read into memory when the run is prepared (configuration may allocate).
// Each event gets the graph tick it is due at: its timestamp / dt, which for logs written
// by LcmLogger is the tick it was sampled at; with `relative` (logs from lcm-logger, whose
// timestamps are wall-clock) the first event is at tick `offset`. In the sample phase
// of tick t the tick only stores t in an atomic; a player thread publishes the events
// due by then. Subscribers receive them asynchronously, as they would live ones.
#include "lcm_entities.hpp"

#include "lcm_bus.hpp"

#include "sotvsa/kernel/error.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <lcm/eventlog.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

namespace sotvsa::lcm {
namespace {

class LcmLogPlayer final : public Entity {
public:
  LcmLogPlayer(Graph& g, std::string name)
      : Entity(g, std::move(name), "LcmLogPlayer",
               "replays an LCM log file onto an LCM bus in step with the graph clock (event due at timestamp / dt)") {
    set_stateful();
    add_parameter("file", file_, "the LCM log file to replay", {}, [this] { loaded_file_.clear(); });
    add_parameter("url", url_, "where to publish (empty: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)", {},
                  [this] {
                    stop_player();
                    bus_.reset();
                  });
    add_parameter("relative", relative_, "timestamps are wall-clock (lcm-logger): the first event is due at `offset`",
                  {}, [this] { loaded_file_.clear(); });
    add_parameter("offset", offset_, "ticks added to every event's due tick", {}, [this] { loaded_file_.clear(); });
    add_typed_command("events", "events in the loaded log",
                      [this] { return static_cast<std::int64_t>(events_.size()); });
    add_typed_command("played", "events published so far",
                      [this] { return static_cast<std::int64_t>(played_.load()); });
    add_typed_command("rewind", "start the log again from its first event", [this] {
      stop_player();
      next_ = 0;
      played_ = 0;
      released_.store(kNever);
    });
  }
  ~LcmLogPlayer() override { stop_player(); }

  void prepare() override {
    if (file_.empty())
      throw Error("LcmLogPlayer '" + name() + "' has no file", name() + ".file", "set its `file` parameter");
    if (loaded_file_ != file_) load();
    if (!bus_) bus_ = LcmBus::open(resolve_url(url_));
    start_player();  // goes on from where the last run left (rewind() starts again)
  }
  void sample(Tick t) override { released_.store(t, std::memory_order_release); }
  void finish_run() override {
    // Everything due by the last tick is on the bus when run() returns.
    const Tick last = released_.load();
    while (player_.joinable() && next_due_.load() <= last && next_.load() < events_.size())
      std::this_thread::sleep_for(std::chrono::microseconds(100));
  }

private:
  struct Event {
    Tick due;
    std::string channel;
    std::vector<std::uint8_t> data;
  };

  void load() {
    stop_player();
    lcm_eventlog_t* log = lcm_eventlog_create(file_.c_str(), "r");
    if (!log)
      throw Error("cannot read the LCM log '" + file_ + "': " + std::strerror(errno), name() + ".file",
                  "check the path (LcmLogger or lcm-logger write these files)");
    events_.clear();
    const double us_per_tick = graph().dt() * 1e6;
    std::int64_t first = 0;
    while (lcm_eventlog_event_t* ev = lcm_eventlog_read_next_event(log)) {
      if (events_.empty()) first = ev->timestamp;
      const double ts = static_cast<double>(relative_ ? ev->timestamp - first : ev->timestamp);
      Event e{static_cast<Tick>(std::llround(ts / us_per_tick)) + offset_,
              std::string(ev->channel, static_cast<std::size_t>(ev->channellen)),
              std::vector<std::uint8_t>(static_cast<std::uint8_t*>(ev->data),
                                        static_cast<std::uint8_t*>(ev->data) + ev->datalen)};
      events_.push_back(std::move(e));
      lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    loaded_file_ = file_;
    next_ = 0;
    played_ = 0;
    released_.store(kNever);
  }

  void start_player() {
    if (player_.joinable()) return;
    stop_ = false;
    player_ = std::thread([this] { play_loop(); });
  }
  void stop_player() {
    if (!player_.joinable()) return;
    stop_ = true;
    player_.join();
  }
  void play_loop() {
    while (!stop_.load()) {
      const Tick released = released_.load(std::memory_order_acquire);
      std::size_t i = next_.load();
      bool sent = false;
      while (i < events_.size() && events_[i].due <= released) {
        const Event& e = events_[i];
        bus_->publish(e.channel, e.data.data(), static_cast<unsigned>(e.data.size()));
        played_.fetch_add(1);
        next_ = ++i;
        sent = true;
      }
      next_due_ = i < events_.size() ? events_[i].due : std::numeric_limits<Tick>::max();
      if (!sent) std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  }

  std::string file_, loaded_file_, url_;
  bool relative_ = false;
  std::int64_t offset_ = 0;
  std::vector<Event> events_;
  std::shared_ptr<LcmBus> bus_;
  std::thread player_;
  std::atomic<bool> stop_{false};
  std::atomic<Tick> released_{kNever};
  std::atomic<std::size_t> next_{0};
  std::atomic<Tick> next_due_{kNever};
  std::atomic<std::uint64_t> played_{0};
};

}  // namespace

void register_log_player(EntityFactory& factory) {
  factory.add<LcmLogPlayer>("LcmLogPlayer", "replays an LCM log file onto a bus in step with the graph clock");
}

}  // namespace sotvsa::lcm
