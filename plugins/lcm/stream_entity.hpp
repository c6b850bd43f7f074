// StreamEntity: the common half of LcmPublisher and LcmLogger. It samples chosen signals
// in the tick and hands them to a writer thread, which encodes them as LCM messages and
// gives them to the derived class's sink (the LCM bus, or a log file).
//
// The one idea is the Tracer's (kernel/tracer.hpp): the entity is stateful, and in its
// sample phase it copies the values of tick t into a row of a preallocated lock-free
// ring (RowRing) — no allocation, no lock, no system call except reading the clock. The
// writer thread is the only one that touches LCM. When the ring is full, a real-time
// run drops the row and counts it; a fast run waits for the writer (overflow = "auto",
// as the Tracer does) unless overflow = "drop".
//
// Row layout: tick, wall clock [ns], signals due, status due, deadline misses, dropped,
// then each stream's columns in the order they were added.
#pragma once

#include "streams.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/spsc_ring.hpp"

#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace sotvsa::lcm {

class StreamEntity : public Entity {
public:
  ~StreamEntity() override;

  std::uint64_t sent() const { return sent_.load(); }
  std::uint64_t dropped() const { return dropped_.load(); }
  std::uint64_t errors() const { return errors_.load(); }
  std::uint64_t waits() const { return waits_.load(); }
  // Blocks until every row sampled so far went through the sink.
  void flush();

  void prepare() override;
  void finish_run() override { flush(); }
  void sample(Tick t) override;
  void forget_signal(const SignalBase& signal) override;

protected:
  // `verb` names the commands: "publish" (publish, publish_joint_state, ...) or "record".
  StreamEntity(Graph& g, std::string name, std::string class_name, std::string doc, const std::string& verb);

  // The sink, on the writer thread: false when the message could not be sent/written.
  virtual bool emit(const std::string& channel, const std::vector<std::uint8_t>& bytes, std::int64_t utime) = 0;
  // Whether the sink is open (a logger without a file samples nothing).
  virtual bool sink_ready() const = 0;
  // Called in prepare(), before the layout: open the bus, check the file.
  virtual void open_sink() {}

  void stop_writer();  // drains the ring first
  // The streams or the sink changed: lay out again (now, if a background run is on).
  void reconfigured();

private:
  // A command `name(signal, ..., channel)` adding the stream `make(signal..., channel)`:
  // args documents the N - 1 signals, then the channel.
  template <std::size_t N, class Make>
  void add_stream_command(std::string name, std::string doc, const ArgumentDoc (&args)[N], Make make);
  template <std::size_t>
  using signal_path_t = const std::string&;  // one per signal of a stream command
  void add_stream(std::unique_ptr<Stream> stream);
  void relayout(Tick t);
  void start_writer();
  void writer_loop();
  void write_row(const double* row);
  void write_status(const double* row);

  std::vector<std::unique_ptr<Stream>> streams_;
  std::string status_channel_;
  std::int64_t divisor_ = 1;
  std::int64_t status_divisor_ = 1000;
  std::int64_t capacity_ = 1 << 14;
  std::string overflow_ = "auto";
  bool drop_always_ = false;
  std::int64_t writer_sleep_us_ = 100;
  std::atomic<std::int64_t> writer_sleep_{100};  // the writer's copy (set between ticks, read by the writer)

  RowRing ring_;
  std::size_t ring_width_ = 0;
  bool layout_ready_ = false;
  double dt_ = 1e-4;

  // The run's deadline misses so far (Graph::run_deadline_misses), for the status.
  std::int64_t deadline_misses_ = 0;
  // Writer-side status bookkeeping (rate over the last status period).
  double last_status_tick_ = -1, last_status_wall_ = 0;

  std::thread writer_;
  std::atomic<bool> stop_writer_{false};
  std::atomic<std::uint64_t> pushed_{0}, rows_done_{0}, sent_{0}, dropped_{0}, errors_{0}, waits_{0};
};

}  // namespace sotvsa::lcm
