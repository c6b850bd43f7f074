#include "subscriber.hpp"

#include "sotvsa/kernel/error.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <algorithm>
#include <cmath>

namespace sotvsa::lcm {

SubscriberBase::SubscriberBase(Graph& g, std::string name, std::string class_name, std::string doc, MessageKind kind)
    : Entity(g, std::move(name), std::move(class_name), std::move(doc)), kind_(kind) {
  const std::string cls = this->class_name();
  auto changed = [this] { configuration_changed(); };
  add_parameter("url", url_, "LCM provider URL (empty: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)", {},
                changed);
  add_parameter("channel", channel_, "the LCM channel to listen to", {}, changed);
  add_parameter("timeout", timeout_, "watchdog: ticks without an accepted message before `timed_out` (and `safe`)",
                [cls](const std::int64_t& n) {
                  if (n < 1) throw Error("timeout must be >= 1 tick", cls + ".timeout");
                });
  add_parameter("safe", safe_, "the values held while timed out, flattened like the message (empty: zeros)", {},
                [this] { safe_changed(); });
  add_parameter("lower", lower_, "optional lower bounds, flattened like the message (empty: none)", {}, changed);
  add_parameter("upper", upper_, "optional upper bounds, flattened like the message (empty: none)", {}, changed);
  auto counter = [](const std::atomic<std::uint64_t>& c) {
    return [&c] { return static_cast<std::int64_t>(c.load()); };
  };
  add_typed_command("accepted", "messages accepted so far", counter(accepted_));
  add_typed_command("rejected_type", "messages of another type on the channel (fingerprint), ignored",
                    counter(rejected_type_));
  add_typed_command("rejected_malformed", "truncated or corrupt messages of the right type, ignored",
                    counter(rejected_malformed_));
  add_typed_command("rejected_values", "messages of the wrong size, with non-finite values or out of bounds, ignored",
                    counter(rejected_values_));
  add_typed_command("last_rejection", "why the last message was rejected (\"\" if none was)",
                    [this] { return last_rejection(); });
  add_typed_command("subscribe", "subscribe now with the current parameters (a run does it before starting)",
                    [this] { subscribe(); });
  for (OutputBase* o : {static_cast<OutputBase*>(&timed_out_out_), static_cast<OutputBase*>(&age_out_),
                        static_cast<OutputBase*>(&source_tick_out_), static_cast<OutputBase*>(&rejected_out_)})
    make_source(*o);
}

SubscriberBase::~SubscriberBase() { stop_receiving(); }  // (the final classes did already)

void SubscriberBase::make_source(OutputBase& out) {
  out.depends_on({});
  out.set_time_dependent(true);
}

std::string SubscriberBase::last_rejection() const {
  std::lock_guard<std::mutex> lock(why_mutex_);
  return last_why_;
}

void SubscriberBase::prepare() { subscribe(); }

void SubscriberBase::safe_changed() {
  const bool finite = safe_.allFinite();
  if (!subscription_ || !finite || (safe_.size() != 0 && static_cast<std::size_t>(safe_.size()) != safe_flat_.size())) {
    configuration_changed();  // checked (and refused) when the next run subscribes
    return;
  }
  std::fill(safe_flat_.begin(), safe_flat_.end(), 0.0);
  for (Eigen::Index i = 0; i < safe_.size(); ++i) safe_flat_[static_cast<std::size_t>(i)] = safe_[i];
}

void SubscriberBase::configuration_changed() {
  subscription_.reset();  // the next run (or subscribe()) checks and subscribes again
  subscribed_key_.clear();
  safe_flat_.assign(payload_width(), 0.0);
  for (Eigen::Index i = 0; i < safe_.size() && i < static_cast<Eigen::Index>(safe_flat_.size()); ++i)
    safe_flat_[static_cast<std::size_t>(i)] = safe_[i];
  have_data_ = false;
  timed_out_ = true;
  polled_tick_ = kNever;
  update_shapes();
}

void SubscriberBase::subscribe() {
  if (channel_.empty())
    throw Error(class_name() + " '" + name() + "' has no channel", name() + ".channel",
                "set its `channel` parameter, e.g. sub.channel = \"KNEE_TAU\"");
  const std::size_t width = payload_width();
  auto check_size = [&](const Eigen::VectorXd& v, const char* what) {
    if (v.size() != 0 && static_cast<std::size_t>(v.size()) != width)
      throw Error(std::string(what) + " has " + std::to_string(v.size()) + " elements but a message has " +
                      std::to_string(width),
                  name() + "." + what, "give it " + std::to_string(width) + " elements, or leave it empty");
  };
  check_size(safe_, "safe");
  check_size(lower_, "lower");
  check_size(upper_, "upper");
  for (Eigen::Index i = 0; i < safe_.size(); ++i)
    if (!std::isfinite(safe_[i])) throw Error("safe must be finite", name() + ".safe");

  safe_flat_.assign(width, 0.0);
  for (Eigen::Index i = 0; i < safe_.size(); ++i) safe_flat_[static_cast<std::size_t>(i)] = safe_[i];
  update_shapes();
  const std::string url = resolve_url(url_);
  const std::string key = url + "\n" + channel_ + "\n" + std::to_string(width);
  if (subscription_ && key == subscribed_key_) return;
  subscription_.reset();  // waits until the old handler is not running
  buffer_.reset(width);
  scratch_.assign(width, 0.0);
  have_data_ = false;
  timed_out_ = true;
  polled_tick_ = kNever;
  bus_ = LcmBus::open(url);
  subscription_ = bus_->subscribe(channel_, [this](const void* d, unsigned n, const char* ch) { on_message(d, n, ch); });
  subscribed_key_ = key;
}

void SubscriberBase::reject(std::atomic<std::uint64_t>& counter, std::string why) {
  counter.fetch_add(1, std::memory_order_relaxed);
  std::lock_guard<std::mutex> lock(why_mutex_);
  last_why_ = std::move(why);
}

void SubscriberBase::on_message(const void* data, std::uint32_t size, const char* channel) {
  const MessageKind got = kind_of(data, size);
  if (got != kind_) {
    reject(rejected_type_, std::string("channel ") + channel + ": expected " + kind_name(kind_) + ", got " +
                               (size < 8 ? "a message of " + std::to_string(size) + " bytes" : kind_name(got)));
    return;
  }
  if (!well_formed(kind_, data, size)) {
    reject(rejected_malformed_, std::string("channel ") + channel + ": a " + kind_name(kind_) + " of " +
                                    std::to_string(size) + " bytes whose lengths do not add up (truncated or corrupt)");
    return;
  }
  std::int64_t tick = 0;
  std::string why;
  if (!decode(data, size, scratch_.data(), tick, why)) {
    reject(why.rfind("malformed", 0) == 0 ? rejected_malformed_ : rejected_values_,
           std::string("channel ") + channel + ": " + why);
    return;
  }
  for (std::size_t i = 0; i < scratch_.size(); ++i) {
    const double v = scratch_[i];
    const auto k = static_cast<Eigen::Index>(i);
    if (!std::isfinite(v)) {
      reject(rejected_values_, std::string("channel ") + channel + ": element " + std::to_string(i) + " is not finite");
      return;
    }
    if ((lower_.size() && v < lower_[k]) || (upper_.size() && v > upper_[k])) {
      reject(rejected_values_, std::string("channel ") + channel + ": element " + std::to_string(i) + " = " +
                                   std::to_string(v) + " is out of its bounds");
      return;
    }
  }
  TripleBuffer::Row& row = buffer_.back();
  std::copy(scratch_.begin(), scratch_.end(), row.values.begin());
  row.tick = tick;
  buffer_.publish();
  accepted_.fetch_add(1, std::memory_order_relaxed);
}

const double* SubscriberBase::payload(Tick t) {
  if (!subscription_) return safe_flat_.data();  // read before any run: the safe value
  if (polled_tick_ != t) {
    polled_tick_ = t;
    if (buffer_.update()) {
      have_data_ = true;
      last_rx_tick_ = t;
    }
    timed_out_ = !have_data_ || t - last_rx_tick_ > timeout_;
  }
  return timed_out_ ? safe_flat_.data() : buffer_.front().values.data();
}

}  // namespace sotvsa::lcm
