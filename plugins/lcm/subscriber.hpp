// SubscriberBase: feeds one LCM channel into output signals, safely.
//
// The one idea: everything that can go wrong with a message is decided on LCM's receive
// thread, and the tick only takes the newest accepted values from a lock-free triple
// buffer. A message is accepted when it is the expected type (fingerprint), its lengths
// add up (wire.hpp: checked before decoding), it has the declared size, and all its
// values are finite and within the optional bounds; anything else is counted by reason
// and ignored. The watchdog is tick-based: when no accepted message came for more than
// `timeout` ticks (or none came yet), `timed_out` is true and the outputs hold the
// declared `safe` value; the next accepted message clears it.
//
// The payload is a flat vector of doubles (e.g. tau_ref then stiffness_ref); a derived
// class decodes its message type into it and slices it into its outputs.
#pragma once

#include "lcm_bus.hpp"
#include "triple_buffer.hpp"
#include "wire.hpp"

#include "sotvsa/kernel/entity.hpp"

#include <atomic>
#include <memory>
#include <mutex>
#include <string>

namespace sotvsa::lcm {

class SubscriberBase : public Entity {
public:
  ~SubscriberBase() override;

  std::uint64_t accepted() const { return accepted_.load(); }
  std::uint64_t rejected_type() const { return rejected_type_.load(); }
  std::uint64_t rejected_malformed() const { return rejected_malformed_.load(); }
  std::uint64_t rejected_values() const { return rejected_values_.load(); }
  std::uint64_t rejected() const { return rejected_type() + rejected_malformed() + rejected_values(); }
  std::string last_rejection() const;

  void prepare() override;

  // One raw message, as the receive thread hands it over: classified, checked, decoded
  // and, if accepted, made the newest values; otherwise counted by reason. Public so that
  // a fuzzer can feed bytes directly, after subscribe() sized the buffers (never while
  // messages arrive on the subscribed channel: the receive thread calls it too).
  void on_message(const void* data, std::uint32_t size, const char* channel);

protected:
  SubscriberBase(Graph& g, std::string name, std::string class_name, std::string doc, MessageKind kind);

  // Doubles in the payload for the current parameters (e.g. 2 * joints).
  virtual std::size_t payload_width() const = 0;
  // Receive thread: decode a well-formed message of the expected kind into `out`
  // (payload_width() doubles) and its tick; false, with the reason, when its size is not
  // the declared one. Allocation is allowed here.
  virtual bool decode(const void* data, std::uint32_t size, double* out, std::int64_t& tick, std::string& why) = 0;
  // Outputs' shapes changed (after a size parameter): tell the kernel.
  virtual void update_shapes() = 0;

  // Tick side: bring the current values up to tick t (idempotent within a tick) and
  // return the payload to read (the message's values, or `safe` while timed out).
  const double* payload(Tick t);
  // Call from the outputs' constructors: no input dependencies, recompute every tick.
  void make_source(OutputBase& out);
  void subscribe();  // (re)subscribe with the current parameters
  // Unsubscribe and wait until the handler is not running. Every final class calls it
  // first thing in its destructor: the receive thread calls decode(), which is gone
  // once the derived part is destroyed.
  void stop_receiving() { subscription_.reset(); }
  // A parameter that shapes the payload changed: drop the subscription (the next run
  // subscribes again) and hold the safe value at the new width. Derived classes call
  // it from their size parameters and at the end of their constructor.
  void configuration_changed();

private:
  // A new `safe` of the payload's width changes only what a timeout holds: the
  // subscription, its data and its watchdog go on (a script sets the safe values from the
  // first references it received); any other width reconfigures.
  void safe_changed();
  void reject(std::atomic<std::uint64_t>& counter, std::string why);

  const MessageKind kind_;
  std::string url_, channel_;
  std::int64_t timeout_ = 1000;  // 0.1 s at 10 kHz
  Eigen::VectorXd safe_, lower_, upper_;

  TripleBuffer buffer_;
  std::vector<double> safe_flat_;  // safe_ (or zeros) at payload_width()
  std::vector<double> scratch_;    // receive thread: decoded payload before the checks
  std::unique_ptr<LcmBus::Subscription> subscription_;
  std::shared_ptr<LcmBus> bus_;
  std::string subscribed_key_;  // url + channel + width of the live subscription

  // Tick state.
  Tick polled_tick_ = kNever;
  Tick last_rx_tick_ = kNever;
  bool have_data_ = false;
  bool timed_out_ = true;

  std::atomic<std::uint64_t> accepted_{0}, rejected_type_{0}, rejected_malformed_{0}, rejected_values_{0};
  mutable std::mutex why_mutex_;  // receive thread and commands only, never the tick
  std::string last_why_;

  Output<bool>& timed_out_out_ = add_output<bool>("timed_out", "watchdog: no accepted message for more than `timeout` "
                                                  "ticks (or none yet); the outputs then hold `safe`",
                                                  [this](bool& out, Tick t) {
                                                    payload(t);
                                                    out = timed_out_;
                                                  });
  Output<std::int64_t>& age_out_ = add_output<std::int64_t>(
      "age", "ticks since the last accepted message (-1: none yet)", [this](std::int64_t& out, Tick t) {
        payload(t);
        out = have_data_ ? t - last_rx_tick_ : -1;
      });
  Output<std::int64_t>& source_tick_out_ = add_output<std::int64_t>(
      "source_tick", "the sender's tick of the values in use (-1: none yet)", [this](std::int64_t& out, Tick t) {
        payload(t);
        out = have_data_ ? buffer_.front().tick : -1;
      });
  Output<std::int64_t>& rejected_out_ = add_output<std::int64_t>(
      "rejected", "messages rejected so far (wrong type, malformed, bad size or values)",
      [this](std::int64_t& out, Tick) { out = static_cast<std::int64_t>(rejected()); });
};

}  // namespace sotvsa::lcm
