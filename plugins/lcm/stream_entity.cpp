#include "stream_entity.hpp"

#include "sotvsa/kernel/graph.hpp"

#include "sotvsa/graph_status_t.hpp"

#include <chrono>
#include <cmath>
#include <ctime>
#include <utility>

namespace sotvsa::lcm {

namespace {
constexpr std::size_t kHeader = 6;  // tick, wall ns, signals due, status due, misses, dropped

std::int64_t monotonic_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);  // vDSO: no system call, no lock
  return std::int64_t{ts.tv_sec} * 1000000000 + ts.tv_nsec;
}

// A counter as a command's result (an int).
std::int64_t count(std::uint64_t n) { return static_cast<std::int64_t>(n); }
}  // namespace

// One command per message type, all alike: the signals' paths, then the channel. The
// paths are resolved in the order given (the first unknown one is the one reported).
template <std::size_t N, class Make>
void StreamEntity::add_stream_command(std::string name, std::string doc, const ArgumentDoc (&args)[N], Make make) {
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    add_typed_command(std::move(name), std::move(doc), args,
                      [this, make](signal_path_t<I>... paths, const std::string& channel) {
                        SignalBase* signals[] = {&graph().signal(paths)...};
                        add_stream(make(*signals[I]..., channel));
                      });
  }(std::make_index_sequence<N - 1>{});
}

StreamEntity::StreamEntity(Graph& g, std::string name, std::string class_name, std::string doc, const std::string& verb)
    : Entity(g, std::move(name), std::move(class_name), std::move(doc)) {
  set_stateful();
  const std::string where = this->class_name();
  add_parameter("divisor", divisor_, "send every `divisor`-th tick of the base rate (1: every tick)",
                [where](const std::int64_t& d) {
                  if (d < 1) throw Error("divisor must be >= 1", where + ".divisor");
                });
  add_parameter("status_divisor", status_divisor_, "send the graph status every `status_divisor` ticks",
                [where](const std::int64_t& d) {
                  if (d < 1) throw Error("status_divisor must be >= 1", where + ".status_divisor");
                });
  add_parameter("capacity", capacity_, "rows buffered between the tick and the writer thread",
                [where](const std::int64_t& c) {
                  if (c < 16) throw Error("capacity must be >= 16 rows", where + ".capacity");
                },
                [this] { reconfigured(); });
  add_parameter("overflow", overflow_,
                "when the ring is full: \"auto\" drops in real-time runs and waits in fast runs, \"drop\" always drops",
                [where](const std::string& s) {
                  if (s != "auto" && s != "drop")
                    throw Error("overflow must be \"auto\" or \"drop\"", where + ".overflow");
                },
                [this] { drop_always_ = overflow_ == "drop"; });
  add_parameter("writer_sleep_us", writer_sleep_us_, "how long the writer thread sleeps when the ring is empty [us]",
                [where](const std::int64_t& us) {
                  if (us < 0) throw Error("writer_sleep_us must be >= 0", where + ".writer_sleep_us");
                },
                [this] { writer_sleep_.store(writer_sleep_us_); });

  add_stream_command(verb,
                     verb + " a signal on a channel (double/int/bool/vector: sotvsa.vector_t, matrix: sotvsa.matrix_t)",
                     {{"signal", "entity.signal"}, {"channel", "LCM channel"}}, make_value_stream);
  add_stream_command(verb + "_joint_references",
                     "per-joint torque and stiffness references as sotvsa.joint_references_t",
                     {{"tau_ref", "entity.signal (vector, one element per joint)"},
                      {"stiffness_ref", "entity.signal (vector, same size)"},
                      {"channel", "LCM channel"}},
                     make_joint_references_stream);
  add_stream_command(verb + "_joint_state", "per-joint measured state (q, dq, tau, stiffness) as sotvsa.joint_state_t",
                     {{"q", "entity.signal"},
                      {"dq", "entity.signal"},
                      {"tau", "entity.signal"},
                      {"stiffness", "entity.signal"},
                      {"channel", "LCM channel"}},
                     make_joint_state_stream);
  add_stream_command(verb + "_robot_state",
                     "a whole-body robot state (q, v, contact points, foot wrenches: vectors of any sizes) as "
                     "sotvsa.robot_state_t",
                     {{"q", "entity.signal (configuration, nq)"},
                      {"v", "entity.signal (velocity, nv)"},
                      {"contact", "entity.signal (1 where a contact point touches, nc)"},
                      {"foot_wrench", "entity.signal (6 per foot, nw)"},
                      {"channel", "LCM channel"}},
                     make_robot_state_stream);
  add_typed_command(verb + "_status",
                    "the graph status (measured tick rate, deadline misses, drops, errors) as sotvsa.graph_status_t, "
                    "every `status_divisor` ticks",
                    {{"channel", "LCM channel"}}, [this](const std::string& channel) {
                      stop_writer();
                      status_channel_ = channel;
                      reconfigured();
                    });
  add_typed_command("sent", "messages handed to the sink so far", [this] { return count(sent()); });
  add_typed_command("dropped", "rows dropped because the ring was full", [this] { return count(dropped()); });
  add_typed_command("errors", "messages the sink refused (LCM send or file write failed)",
                    [this] { return count(errors()); });
  add_typed_command("waits", "ticks that waited for the writer (fast runs with overflow = \"auto\")",
                    [this] { return count(waits()); });
  add_typed_command("flush", "wait until every sampled row went through the sink", [this] { flush(); });
  add_state_output<std::int64_t>("drops", "rows dropped so far (the ring was full)", [this](std::int64_t& out, Tick) {
    out = static_cast<std::int64_t>(dropped_.load(std::memory_order_relaxed));
  });
}

StreamEntity::~StreamEntity() { stop_writer(); }

void StreamEntity::add_stream(std::unique_ptr<Stream> stream) {
  for (const auto& s : streams_)
    if (s->channel() == stream->channel())
      throw Error("channel " + stream->channel() + " is already " + "used by " + name(), name(),
                  "give each published signal its own channel");
  stop_writer();
  streams_.push_back(std::move(stream));
  reconfigured();
}

void StreamEntity::reconfigured() {
  layout_ready_ = false;
  // Inside a background run this command runs between two ticks on the ticking thread:
  // lay out now so that the new channel starts at the next tick, not at the next run.
  if (graph().running()) {
    open_sink();
    relayout(graph().now());
  }
}

void StreamEntity::forget_signal(const SignalBase& signal) {
  for (auto& s : streams_) s->forget(signal);
}

void StreamEntity::prepare() {
  open_sink();
  relayout(graph().now());  // sizes may have changed since the last run
}

void StreamEntity::relayout(Tick t) {
  stop_writer();
  dt_ = graph().dt();  // the writer reads it: set while it is stopped
  std::size_t width = kHeader;
  for (auto& s : streams_) {
    s->layout(t);
    width += s->width();
  }
  if (width != ring_width_ || ring_.capacity() != static_cast<std::size_t>(capacity_)) {
    ring_.reset(static_cast<std::size_t>(capacity_), width);
    ring_width_ = width;
  }
  layout_ready_ = true;
  pushed_ = rows_done_ = 0;
  last_status_tick_ = -1;
  if (!streams_.empty() || !status_channel_.empty()) start_writer();
}

void StreamEntity::sample(Tick t) {
  if (!layout_ready_ || !writer_.joinable() || !sink_ready()) return;
  const bool signals_due = !streams_.empty() && t % divisor_ == 0;
  const bool status_due = !status_channel_.empty() && t % status_divisor_ == 0;
  const std::int64_t now_ns = monotonic_ns();
  // The scheduler's own count (the deadlines missed so far, a stall counted once per
  // period it lasted); 0 in a run as fast as possible.
  deadline_misses_ = static_cast<std::int64_t>(graph().realtime_run() ? graph().run_deadline_misses() : 0);
  if (!signals_due && !status_due) return;
  double* row = ring_.slot();
  while (!row) {
    if (drop_always_ || graph().realtime_run()) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    waits_.fetch_add(1, std::memory_order_relaxed);
    std::this_thread::yield();  // fast run: wait for the writer rather than lose data
    row = ring_.slot();
  }
  row[0] = static_cast<double>(t);
  row[1] = static_cast<double>(now_ns);
  row[2] = signals_due ? 1.0 : 0.0;
  row[3] = status_due ? 1.0 : 0.0;
  row[4] = static_cast<double>(deadline_misses_);
  row[5] = static_cast<double>(dropped_.load(std::memory_order_relaxed));
  if (signals_due) {
    double* cols = row + kHeader;
    for (const auto& s : streams_) {
      s->sample(t, cols);
      cols += s->width();
    }
  }
  ring_.publish();
  pushed_.fetch_add(1, std::memory_order_release);
}

void StreamEntity::flush() {
  if (!writer_.joinable()) return;
  while (rows_done_.load(std::memory_order_acquire) < pushed_.load(std::memory_order_acquire))
    std::this_thread::sleep_for(std::chrono::microseconds(100));
}

void StreamEntity::start_writer() {
  if (writer_.joinable()) return;
  stop_writer_ = false;
  writer_ = std::thread([this] { writer_loop(); });
}

void StreamEntity::stop_writer() {
  if (!writer_.joinable()) return;
  stop_writer_ = true;
  writer_.join();
}

void StreamEntity::writer_loop() {
  ring_.drain_until(stop_writer_, rows_done_, [this] { return writer_sleep_.load(std::memory_order_relaxed); },
                    [this](const double* row) { write_row(row); });
}

void StreamEntity::write_row(const double* row) {
  const auto tick = static_cast<Tick>(row[0]);
  const auto utime = static_cast<std::int64_t>(std::llround(static_cast<double>(tick) * dt_ * 1e6));
  if (row[2] != 0.0) {
    const double* cols = row + kHeader;
    for (const auto& s : streams_) {
      const auto& bytes = s->encode(cols, tick, utime);
      if (emit(s->channel(), bytes, utime)) sent_.fetch_add(1, std::memory_order_relaxed);
      else errors_.fetch_add(1, std::memory_order_relaxed);
      cols += s->width();
    }
  }
  if (row[3] != 0.0) write_status(row);
}

void StreamEntity::write_status(const double* row) {
  sotvsa::graph_status_t msg{};
  msg.tick = static_cast<Tick>(row[0]);
  msg.utime = static_cast<std::int64_t>(std::llround(row[0] * dt_ * 1e6));
  msg.graph = name();
  // Ticks per wall-clock second since the previous status (0 for the first one).
  const double wall = row[1];
  msg.rate_hz = last_status_tick_ >= 0 && wall > last_status_wall_
                    ? (row[0] - last_status_tick_) / ((wall - last_status_wall_) * 1e-9)
                    : 0.0;
  last_status_tick_ = row[0];
  last_status_wall_ = wall;
  msg.deadline_misses = static_cast<std::int64_t>(row[4]);
  msg.dropped = static_cast<std::int64_t>(row[5]);
  msg.errors = static_cast<std::int64_t>(errors_.load());
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(msg.getEncodedSize()));
  msg.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  if (emit(status_channel_, bytes, msg.utime)) sent_.fetch_add(1, std::memory_order_relaxed);
  else errors_.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace sotvsa::lcm
