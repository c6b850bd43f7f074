#include "sotvsa/kernel/tracer.hpp"

#include "sotvsa/kernel/graph.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

namespace sotvsa {

Tracer::Tracer(Graph& graph, std::string name)
    : Entity(graph, std::move(name), "Tracer", "records signals each tick and writes them to a CSV file") {
  set_stateful();
  add_parameter("decimation", decimation_, "record one tick in every `decimation` ticks",
                [](const std::int64_t& d) {
                  if (d < 1) throw Error("decimation must be >= 1", "Tracer.decimation");
                });
  add_parameter("capacity", capacity_, "rows buffered between the tick and the writer thread",
                [](const std::int64_t& c) {
                  if (c < 16) throw Error("capacity must be >= 16 rows", "Tracer.capacity");
                });
  add_typed_command("record", "record a signal, given as 'entity.signal'", {{"signal", "entity.signal"}},
                    [this](const std::string& path) { record(this->graph().signal(path)); });
  add_typed_command("open", "start writing to a CSV file (columns: tick, time, then the recorded signals)",
                    {{"path", "file to write"}}, [this](const std::string& path) { open(path); });
  add_typed_command("close", "write what is pending and close the file", [this] { close(); });
  add_typed_command("flush", "wait until every recorded row is in the file", [this] { flush(); });
  add_typed_command("dropped", "rows dropped because the writer fell behind (real-time runs only)",
                    [this] { return static_cast<std::int64_t>(dropped()); });
  add_typed_command("rows", "rows written so far", [this] { return static_cast<std::int64_t>(rows_written()); });
}

Tracer::~Tracer() {
  try {
    close();
  } catch (const Error& e) {  // a destructor must not throw: say it instead
    std::fprintf(stderr, "%s\n", e.what());
  }
}

// Called right after the failing stdio call, which set errno (EIO if it did not).
void Tracer::note_write_error() {
  int expected = 0;
  const int e = errno != 0 ? errno : EIO;
  if (write_errno_.compare_exchange_strong(expected, e)) rows_before_error_ = rows_written_.load();
}

void Tracer::throw_if_write_failed() {
  const int e = write_errno_.load();
  if (e == 0) return;
  write_errno_ = 0;  // reported once
  throw Error("writing " + path_ + " failed after " + std::to_string(rows_before_error_.load()) +
                  " rows: " + std::strerror(e) + "; the rows after that are lost",
              name(), "free space on that disk, or open() another file");
}

std::vector<const SignalBase*> Tracer::recorded() const {
  std::vector<const SignalBase*> out;
  for (const auto& c : columns_)
    if (c.signal) out.push_back(c.signal);
  return out;
}

std::vector<std::string> Tracer::labels() const {
  std::vector<std::string> out;
  for (const auto& c : columns_)
    if (c.signal) out.push_back(c.label.empty() ? c.signal->path() : c.label);
  return out;
}

void Tracer::record(SignalBase& signal, const std::string& label) {
  if (ring_ready_)
    throw Error("cannot add " + signal.path() + " to tracer " + name() + " after recording started", name(),
                "close() it, record() the signals, then open() a new file");
  for (const auto& c : columns_)
    if (c.signal == &signal) return;
  columns_.push_back({&signal, label, -1});
}

void Tracer::open(const std::string& path) {
  close();
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f)
    throw Error("cannot open '" + path + "' for writing: " + std::strerror(errno), name(),
                "check that the folder exists and is writable");
  file_ = f;
  path_ = path;
  ring_ready_ = false;
  rows_written_ = rows_pushed_ = dropped_ = 0;
  write_errno_ = 0;
  stop_writer_ = false;
  // Size the ring and write the header now, outside any tick, when the recorded signals
  // can be evaluated; otherwise (e.g. not wired yet) the first sample does it.
  if (!columns_.empty()) {
    try {
      allocate_ring(graph().now());
    } catch (const Error&) {
    }
  }
}

void Tracer::close() {
  if (writer_.joinable()) {
    stop_writer_ = true;
    writer_.join();
  }
  if (file_) {
    if (std::fclose(file_) != 0) note_write_error();
    file_ = nullptr;
  }
  ring_ready_ = false;
  throw_if_write_failed();
}

void Tracer::flush() {
  if (!file_) return;
  while (rows_written_.load() < rows_pushed_.load()) std::this_thread::sleep_for(std::chrono::microseconds(200));
  // The writer thread owns the FILE while running; stdio locks it, so this is safe.
  if (std::fflush(file_) != 0) note_write_error();
  throw_if_write_failed();
}

void Tracer::prepare() {
  for (const auto& c : columns_)
    if (c.signal && c.signal->is_input() && !static_cast<InputBase*>(c.signal)->ready())
      static_cast<InputBase*>(c.signal)->throw_unplugged();
}

void Tracer::allocate_ring(Tick t) {
  // A signal deleted while an earlier file was recording left a null column: a new
  // file's layout is fixed here, so drop it (write_header would dereference it).
  columns_.erase(std::remove_if(columns_.begin(), columns_.end(), [](const Column& c) { return !c.signal; }),
                 columns_.end());
  std::size_t width = 2;
  for (auto& c : columns_) {
    c.width = c.signal ? c.signal->write_flat(t, nullptr, 0) : 0;
    width += static_cast<std::size_t>(c.width);
  }
  ring_.reset(static_cast<std::size_t>(capacity_), width);
  write_header();
  ring_ready_ = true;
  // The writer starts only once the ring exists: it never reads a ring being reset.
  if (!writer_.joinable()) writer_ = std::thread([this] { writer_loop(); });
}

void Tracer::write_header() {
  std::string header = "tick,time";
  for (const auto& c : columns_) {
    const std::string p = c.label.empty() ? c.signal->path() : c.label;
    if (c.width == 1 && c.signal->type() != ValueType::Vector) header += "," + p;
    else
      for (Eigen::Index i = 0; i < c.width; ++i) header += "," + p + "[" + std::to_string(i) + "]";
  }
  header += "\n";
  if (std::fputs(header.c_str(), file_) < 0) note_write_error();
}

void Tracer::sample(Tick t) {
  if (!file_ || columns_.empty() || t % decimation_ != 0) return;
  if (!ring_ready_) allocate_ring(t);  // first sample: the warm-up allocation
  double* row = ring_.slot();
  while (!row) {
    if (graph().realtime_run()) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    std::this_thread::yield();  // fast run: wait for the writer rather than lose data
    row = ring_.slot();
  }
  row[0] = static_cast<double>(t);
  row[1] = static_cast<double>(t) * graph().dt();
  std::size_t offset = 2;
  for (const auto& c : columns_) {
    if (c.signal) {
      const Eigen::Index n = c.signal->write_flat(t, row + offset, c.width);
      for (Eigen::Index i = n; i < c.width; ++i) row[offset + static_cast<std::size_t>(i)] = std::nan("");
    } else {
      for (Eigen::Index i = 0; i < c.width; ++i)
        row[offset + static_cast<std::size_t>(i)] = std::numeric_limits<double>::quiet_NaN();
    }
    offset += static_cast<std::size_t>(c.width);
  }
  ring_.publish();
  rows_pushed_.fetch_add(1, std::memory_order_release);
}

void Tracer::forget_signal(const SignalBase& signal) {
  for (auto& c : columns_)
    if (c.signal == &signal) c.signal = nullptr;  // its columns become NaN, the layout stays
  if (!ring_ready_)
    columns_.erase(std::remove_if(columns_.begin(), columns_.end(), [](const Column& c) { return !c.signal; }),
                   columns_.end());
}

void Tracer::write_row(const double* row) {
  const std::size_t width = ring_.width();
  line_.resize(width * 26 + 2);
  char* p = line_.data();
  char* end = line_.data() + line_.size();
  for (std::size_t i = 0; i < width; ++i) {
    if (i) *p++ = ',';
    if (i == 0) p = std::to_chars(p, end, static_cast<long long>(row[0])).ptr;
    else p = std::to_chars(p, end, row[i]).ptr;
  }
  *p++ = '\n';
  const auto n = static_cast<std::size_t>(p - line_.data());
  if (std::fwrite(line_.data(), 1, n, file_) != n) note_write_error();
}

void Tracer::writer_loop() {
  ring_.drain_until(stop_writer_, rows_written_, [] { return 500; },
                    [this](const double* row) { write_row(row); });
  if (std::fflush(file_) != 0) note_write_error();
}

}  // namespace sotvsa
