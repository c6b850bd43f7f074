// Tracer: records signals each tick and writes them to a CSV file.
//
// The tracer is stateful: in the sample phase of each tick it reads every recorded
// signal at t (forcing its evaluation, like a sink) and copies the values into a
// preallocated ring; a writer thread turns the rows into CSV lines. The tick never
// allocates, never locks and never touches the file. In a fast (non-real-time) run a
// full ring makes the tick wait for the writer, so nothing is lost; in a real-time run
// a full ring drops the row and counts it (`dropped`).
//
// CSV columns: tick, time, then one column per scalar (vectors as name[0], name[1], ...).
#pragma once

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/spsc_ring.hpp"

#include <atomic>
#include <cstdio>
#include <thread>

namespace sotvsa {

class Tracer final : public Entity {
public:
  Tracer(Graph& graph, std::string name);
  ~Tracer() override;

  // `label` names its columns instead of the signal's path (a boundary's output recorded
  // as the signal it carries).
  void record(SignalBase& signal, const std::string& label = "");
  void open(const std::string& path);  // starts the writer thread
  // Both throw an Error if writing the file failed (disk full, quota, I/O error): what
  // failed, after how many rows, and errno's reason; the rows after it are lost.
  void close();                        // drains, flushes, stops the writer
  void flush();                        // waits until every recorded row is written

  std::uint64_t rows_written() const { return rows_written_.load(); }
  std::uint64_t dropped() const { return dropped_.load(); }
  const std::string& path() const { return path_; }
  // The recorded signals, in column order (a deleted one is gone from the list), and the
  // names of their columns.
  std::vector<const SignalBase*> recorded() const;
  std::vector<std::string> labels() const;
  bool recording() const { return file_ != nullptr; }  // open() and not yet close()d

  void prepare() override;
  void finish_run() override { flush(); }  // a run's rows are in the file when it returns
  void sample(Tick t) override;
  void forget_signal(const SignalBase& signal) override;

private:
  void writer_loop();
  void write_header();
  void write_row(const double* row);
  void allocate_ring(Tick t);
  void note_write_error();              // the first failure only (writer thread or caller)
  void throw_if_write_failed();

  struct Column {
    SignalBase* signal;
    std::string label;   // column name; empty: the signal's path
    Eigen::Index width;  // doubles it flattens to, fixed at the first sample
  };
  std::vector<Column> columns_;
  std::int64_t decimation_ = 1;
  std::int64_t capacity_ = 1 << 14;
  RowRing ring_;
  bool ring_ready_ = false;
  std::string path_;
  std::FILE* file_ = nullptr;
  std::thread writer_;
  std::atomic<bool> stop_writer_{false};
  std::atomic<std::uint64_t> rows_written_{0}, rows_pushed_{0}, dropped_{0};
  std::vector<char> line_;  // writer-side formatting buffer
  std::atomic<int> write_errno_{0};                 // 0: no write failed
  std::atomic<std::uint64_t> rows_before_error_{0};
};

}  // namespace sotvsa
