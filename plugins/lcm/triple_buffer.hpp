// A lock-free triple buffer of fixed-width rows of doubles: one writer thread (LCM's
// receive thread) and one reader (the tick).
//
// The one idea: three slots, of which the writer owns one (back), the reader owns one
// (front) and the third (middle) is exchanged atomically together with a "fresh" bit.
// The writer never waits for the reader and the reader never waits for the writer; the
// reader always gets the newest complete row, and rows it was too slow to see are simply
// overwritten (for a subscriber only the latest value matters). Storage is allocated by
// reset() and never again.
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

namespace sotvsa::lcm {

class TripleBuffer {
public:
  struct Row {
    std::vector<double> values;
    std::int64_t tick = 0;  // the sender's tick
  };

  // Not thread-safe: only while no writer runs (before subscribing).
  void reset(std::size_t width) {
    for (auto& r : rows_) r.values.assign(width, 0.0);
    back_ = 0;
    front_ = 1;
    middle_.store(2);
  }

  // Writer: fill back(), then publish() makes it the newest row.
  Row& back() { return rows_[back_]; }
  void publish() { back_ = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel) & kIndex; }

  // Reader: take the newest row if one came since the last call (true), then front().
  bool update() {
    if (!(middle_.load(std::memory_order_acquire) & kFresh)) return false;
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    return true;
  }
  const Row& front() const { return rows_[front_]; }

private:
  static constexpr std::uint8_t kIndex = 3, kFresh = 4;
  Row rows_[3];
  std::uint8_t back_ = 0, front_ = 1;
  std::atomic<std::uint8_t> middle_{2};
};

}  // namespace sotvsa::lcm
