#include "lcm_bus.hpp"

#include "sotvsa/kernel/error.hpp"

#include <cstdlib>
#include <map>
#include <mutex>

namespace sotvsa::lcm {

std::string resolve_url(const std::string& parameter) {
  if (!parameter.empty()) return parameter;
  if (const char* env = std::getenv("LCM_DEFAULT_URL"); env && *env) return env;
  return kDefaultUrl;
}

namespace {
std::mutex g_buses_mutex;  // configuration time only: opening and closing buses
std::map<std::string, std::weak_ptr<LcmBus>>& buses() {
  static std::map<std::string, std::weak_ptr<LcmBus>> m;
  return m;
}
bool writes_a_file(const std::string& url) {
  return url.rfind("file://", 0) == 0 && url.find("mode=w") != std::string::npos;
}
}  // namespace

std::shared_ptr<LcmBus> LcmBus::open(const std::string& url) {
  std::lock_guard<std::mutex> lock(g_buses_mutex);
  if (auto existing = buses()[url].lock()) return existing;
  std::shared_ptr<LcmBus> bus(new LcmBus(url));
  bus->self_ = bus;
  buses()[url] = bus;
  // A write-only log file has nothing to receive; every other provider gets its receive
  // thread now, so that queued messages (memq) never pile up unhandled.
  if (!writes_a_file(url)) bus->start_receiving();
  return bus;
}

LcmBus::LcmBus(std::string url) : url_(std::move(url)) {
  lcm_ = lcm_create(url_.c_str());
  if (!lcm_)
    throw Error("LCM cannot open provider '" + url_ + "'", "lcm",
                "check the URL (udpm://group:port?ttl=0, memq://, file:///path?mode=w); for udpm the host needs a "
                "multicast route (ip route add 224.0.0.0/4 dev lo)");
}

LcmBus::~LcmBus() {
  stop_ = true;
  if (receiver_.joinable()) receiver_.join();
  lcm_destroy(lcm_);
  std::lock_guard<std::mutex> lock(g_buses_mutex);
  auto it = buses().find(url_);
  if (it != buses().end() && it->second.expired()) buses().erase(it);
}

bool LcmBus::publish(const std::string& channel, const void* data, unsigned size) {
  return lcm_publish(lcm_, channel.c_str(), data, size) == 0;
}

void LcmBus::start_receiving() {
  if (receiver_.joinable()) return;
  receiver_ = std::thread([this] { receive_loop(); });
}

void LcmBus::receive_loop() {
  // A timeout, so that the destructor's stop request is seen within 20 ms.
  while (!stop_.load()) {
    if (waiting_.load() > 0) {  // let an unsubscribing thread in (std::mutex is not fair)
      std::this_thread::yield();
      continue;
    }
    std::lock_guard<std::mutex> lock(handle_mutex_);
    lcm_handle_timeout(lcm_, 20);
  }
}

void LcmBus::dispatch(const lcm_recv_buf_t* rbuf, const char* channel, void* user) {
  auto* sub = static_cast<Subscription*>(user);
  sub->handler_(rbuf->data, rbuf->data_size, channel);
}

LcmBus::Subscription::Subscription(std::shared_ptr<LcmBus> bus, Handler handler)
    : bus_(std::move(bus)), handler_(std::move(handler)) {}

LcmBus::Subscription::~Subscription() {
  if (!lcm_sub_) return;
  lcm_unsubscribe(bus_->lcm_, lcm_sub_);
  // The handler may be running right now (LCM calls it without its lock held): wait for
  // the receive thread to leave lcm_handle; after that LCM no longer knows this handler.
  bus_->waiting_.fetch_add(1);
  { std::lock_guard<std::mutex> lock(bus_->handle_mutex_); }
  bus_->waiting_.fetch_sub(1);
}

std::unique_ptr<LcmBus::Subscription> LcmBus::subscribe(const std::string& channel, Handler handler) {
  if (writes_a_file(url_))
    throw Error("cannot subscribe to '" + channel + "' on '" + url_ + "': it is a log file opened for writing", url_,
                "subscribe on the live URL, or replay the log with an LcmLogPlayer");
  std::unique_ptr<Subscription> sub(new Subscription(self_.lock(), std::move(handler)));
  sub->lcm_sub_ = lcm_subscribe(lcm_, channel.c_str(), &LcmBus::dispatch, sub.get());
  if (!sub->lcm_sub_) throw Error("LCM refused the subscription to channel '" + channel + "'", url_);
  start_receiving();
  return sub;
}

}  // namespace sotvsa::lcm
