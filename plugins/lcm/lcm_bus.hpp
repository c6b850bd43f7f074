// LcmBus: one LCM instance per provider URL in this process, shared by every entity
// that uses that URL, with one receive thread that dispatches to the subscribers.
//
// Sharing matters for correctness, not only for sockets: a `memq://` instance only
// delivers to itself, so a publisher and a subscriber of the same graph (or of two
// graphs of one test) must share it to see each other. The receive thread is the only
// caller of lcm_handle; publishing (from the entities' writer threads) is thread-safe in
// LCM. Handlers run on the receive thread, never on a ticking thread.
#pragma once

#include <lcm/lcm.h>

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace sotvsa::lcm {

// The URL an entity uses: its `url` parameter if set, else $LCM_DEFAULT_URL, else
// udpm://239.255.76.67:7667?ttl=0 (the standard LCM group, never leaving the host).
std::string resolve_url(const std::string& parameter);
inline constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";

class LcmBus {
public:
  // The bus of this URL, created on first use (throws Error if LCM refuses the URL).
  static std::shared_ptr<LcmBus> open(const std::string& url);
  ~LcmBus();
  LcmBus(const LcmBus&) = delete;
  LcmBus& operator=(const LcmBus&) = delete;

  const std::string& url() const { return url_; }
  // Thread-safe; returns false when LCM could not send.
  bool publish(const std::string& channel, const void* data, unsigned size);

  // Raw bytes of one message and its channel, on the receive thread.
  using Handler = std::function<void(const void* data, unsigned size, const char* channel)>;
  class Subscription {
  public:
    ~Subscription();
    Subscription(const Subscription&) = delete;
    Subscription& operator=(const Subscription&) = delete;

  private:
    friend class LcmBus;
    Subscription(std::shared_ptr<LcmBus> bus, Handler handler);
    std::shared_ptr<LcmBus> bus_;
    Handler handler_;
    lcm_subscription_t* lcm_sub_ = nullptr;
  };
  // Subscribe to a channel (an LCM regular expression); unsubscribed when the returned
  // object is destroyed, after which the handler is never called again.
  std::unique_ptr<Subscription> subscribe(const std::string& channel, Handler handler);

private:
  explicit LcmBus(std::string url);
  void start_receiving();
  void receive_loop();
  static void dispatch(const lcm_recv_buf_t* rbuf, const char* channel, void* user);

  std::string url_;
  lcm_t* lcm_ = nullptr;
  std::weak_ptr<LcmBus> self_;
  std::thread receiver_;
  std::atomic<bool> stop_{false};
  // Held by the receive thread around lcm_handle. LCM releases its own lock while a
  // handler runs, so lcm_unsubscribe alone does not mean "not running": a subscription
  // waits on this mutex after unsubscribing, then its handler can be destroyed.
  std::mutex handle_mutex_;
  std::atomic<int> waiting_{0};
};

}  // namespace sotvsa::lcm
