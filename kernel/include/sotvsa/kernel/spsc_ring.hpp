// A single-producer single-consumer ring of fixed-width rows of doubles.
//
// The real-time thread pushes rows (a tick's samples) and a writer thread pops them.
// Storage is allocated once by reset(); push and pop never allocate, never lock.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <thread>
#include <vector>

namespace sotvsa {

class RowRing {
public:
  void reset(std::size_t rows, std::size_t width) {
    width_ = width;
    rows_ = rows;
    data_.assign(rows * width, 0.0);
    head_.store(0);
    tail_.store(0);
  }
  std::size_t width() const { return width_; }
  std::size_t capacity() const { return rows_; }
  bool empty() const { return head_.load(std::memory_order_acquire) == tail_.load(std::memory_order_acquire); }
  std::size_t size() const {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }

  // Producer: a slot to fill, or nullptr when full. publish() makes it visible.
  double* slot() {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= rows_) return nullptr;
    return &data_[(head % rows_) * width_];
  }
  void publish() { head_.fetch_add(1, std::memory_order_release); }

  // Consumer: the oldest row, or nullptr when empty. release() frees it.
  const double* front() const {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (head_.load(std::memory_order_acquire) == tail) return nullptr;
    return &data_[(tail % rows_) * width_];
  }
  void release() { tail_.fetch_add(1, std::memory_order_release); }

  // The consumer thread's whole loop: each row, oldest first, to `consume`, then freed and
  // counted in `done` (release order: who reads `done` sees what consume did); a sleep of
  // `idle_us()` microseconds when the ring is empty; back once `stop` is set and every row
  // pushed before it is consumed.
  template <class IdleMicros, class Consume>
  void drain_until(const std::atomic<bool>& stop, std::atomic<std::uint64_t>& done, IdleMicros idle_us,
                   Consume consume) {
    for (;;) {
      bool consumed = false;
      while (const double* row = front()) {
        consume(row);
        release();
        done.fetch_add(1, std::memory_order_release);
        consumed = true;
      }
      if (stop.load()) {
        if (!front()) return;
        continue;
      }
      if (!consumed) std::this_thread::sleep_for(std::chrono::microseconds(idle_us()));
    }
  }

private:
  std::vector<double> data_;
  std::size_t width_ = 0, rows_ = 0;
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
};

}  // namespace sotvsa
