// LcmLogger: records chosen signals into an LCM log file (the format of lcm-logger, read
// by lcm-logplayer, lcm-spy and LcmLogPlayer), through the same ring and writer thread as
// the publisher. Each event's timestamp is the sample's graph time, so a log replays on
// the graph's clock whatever the run's wall-clock speed was.
#include "lcm_entities.hpp"

#include "stream_entity.hpp"

#include "sotvsa/kernel/error.hpp"

#include <lcm/eventlog.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace sotvsa::lcm {
namespace {

class LcmLogger final : public StreamEntity {
public:
  LcmLogger(Graph& g, std::string name)
      : StreamEntity(g, std::move(name), "LcmLogger",
                     "records signals into an LCM log file (lcm-logplayer, lcm-spy, LcmLogPlayer read it); event "
                     "timestamps are graph time",
                     "record") {
    add_typed_command("open", "start a new log file (overwrites it)", {{"path", "file to write"}},
                      [this](const std::string& path) { open(path); });
    add_typed_command("close", "write what is pending and close the file", [this] { close(); });
  }
  ~LcmLogger() override { close(); }

  void finish_run() override {
    StreamEntity::finish_run();  // the ring is drained: the writer is idle
    if (log_) std::fflush(log_->f);  // a run's events are in the file when it returns
  }

private:
  void open(const std::string& path) {
    close();
    log_ = lcm_eventlog_create(path.c_str(), "w");
    if (!log_)
      throw Error("cannot open '" + path + "' for writing: " + std::strerror(errno), name(),
                  "check that the folder exists and is writable");
    path_ = path;
    eventnum_ = 0;
    reconfigured();
  }
  void close() {
    stop_writer();  // drains the ring into the file first
    if (log_) lcm_eventlog_destroy(log_);
    log_ = nullptr;
  }
  bool sink_ready() const override { return log_ != nullptr; }
  bool emit(const std::string& channel, const std::vector<std::uint8_t>& bytes, std::int64_t utime) override {
    lcm_eventlog_event_t ev{};
    ev.eventnum = eventnum_++;
    ev.timestamp = utime;
    ev.channellen = static_cast<std::int32_t>(channel.size());
    ev.datalen = static_cast<std::int32_t>(bytes.size());
    ev.channel = const_cast<char*>(channel.c_str());  // the C API is not const-correct; it only reads
    ev.data = const_cast<std::uint8_t*>(bytes.data());
    return lcm_eventlog_write_event(log_, &ev) == 0;
  }

  lcm_eventlog_t* log_ = nullptr;
  std::string path_;
  std::int64_t eventnum_ = 0;
};

}  // namespace

void register_logger(EntityFactory& factory) {
  factory.add<LcmLogger>("LcmLogger", "records signals into an LCM log file (open(path), record(signal, channel))");
}

}  // namespace sotvsa::lcm
