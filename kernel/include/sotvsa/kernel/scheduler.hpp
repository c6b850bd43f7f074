// What a run is asked to do and what it measured.
//
// Real-time pacing sleeps to an absolute deadline (CLOCK_MONOTONIC) and spins the last
// few microseconds, so jitter is the wake-up error of the machine, not of the loop.
// Jitter and compute time go into fixed histograms: measuring allocates nothing.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>

namespace sotvsa {

using Tick = std::int64_t;

struct RunOptions {
  bool realtime = false;       // pace ticks at dt seconds of wall time
  double spin_us = 30.0;       // real time: busy-wait this long before each deadline
  // Called every progress_every ticks from the ticking thread (e.g. a progress bar).
  std::function<void(Tick done, Tick total)> progress;
  Tick progress_every = 0;
};

// Microsecond histogram with a 0.1 µs bin up to 1 ms, and an overflow count.
struct LatencyHistogram {
  static constexpr int kBins = 10000;
  std::array<std::uint32_t, kBins> bins{};
  std::uint64_t count = 0, overflow = 0;
  double max_us = 0.0, sum_us = 0.0;
  void add(double us);
  double mean() const { return count ? sum_us / static_cast<double>(count) : 0.0; }
  double percentile(double p) const;  // in µs, bin resolution
};

struct RunStats {
  Tick ticks = 0;
  double wall_s = 0.0;
  LatencyHistogram compute;  // time spent in each tick
  LatencyHistogram jitter;   // real time only: wake-up lateness vs the deadline
  std::uint64_t deadline_misses = 0;  // real time only: ticks that ended after their period
  bool realtime = false;
  std::string summary() const;
};

}  // namespace sotvsa
