// LcmPublisher: publishes chosen signals on LCM channels every `divisor` ticks, from a
// writer thread fed by the tick through a lock-free ring (see stream_entity.hpp).
#include "lcm_entities.hpp"

#include "lcm_bus.hpp"
#include "stream_entity.hpp"

#include "sotvsa/kernel/graph.hpp"

namespace sotvsa::lcm {
namespace {

class LcmPublisher final : public StreamEntity {
public:
  LcmPublisher(Graph& g, std::string name)
      : StreamEntity(g, std::move(name), "LcmPublisher",
                     "publishes signals on LCM channels at a divisor of the base rate; the tick only fills a "
                     "preallocated ring, a writer thread encodes and sends",
                     "publish") {
    add_parameter("url", url_,
                  "LCM provider URL (empty: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0); "
                  "e.g. memq:// or file:///tmp/run.lcmlog?mode=w",
                  {}, [this] {
                    stop_writer();
                    bus_.reset();
                  });
    add_typed_command("url_in_use", "the URL the publisher sends to (after resolving the default)",
                      [this] { return bus_ ? bus_->url() : resolve_url(url_); });
  }
  ~LcmPublisher() override { stop_writer(); }  // before bus_ goes: the writer uses it

private:
  void open_sink() override {
    if (!bus_) bus_ = LcmBus::open(resolve_url(url_));
  }
  bool sink_ready() const override { return bus_ != nullptr; }
  bool emit(const std::string& channel, const std::vector<std::uint8_t>& bytes, std::int64_t) override {
    return bus_->publish(channel, bytes.data(), static_cast<unsigned>(bytes.size()));
  }

  std::string url_;
  std::shared_ptr<LcmBus> bus_;
};

}  // namespace

void register_publisher(EntityFactory& factory) {
  factory.add<LcmPublisher>("LcmPublisher", "publishes signals on LCM channels (publish(signal, channel))");
}

}  // namespace sotvsa::lcm
