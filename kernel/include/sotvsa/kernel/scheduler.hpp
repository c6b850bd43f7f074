// What a run is asked to do and what it measured.
//
// Real-time pacing sleeps to an absolute deadline (CLOCK_MONOTONIC) and spins the last
// few microseconds, so jitter is the wake-up error of the machine, not of the loop.
// Jitter and compute time go into fixed histograms: measuring allocates nothing.
#pragma once

#include "sotvsa/kernel/work_share.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace sotvsa {

using Tick = std::int64_t;

struct RunOptions {
  bool realtime = false;       // pace ticks at dt seconds of wall time
  double spin_us = 30.0;       // real time: busy-wait this long before each deadline
  // Real time: the run's thread pinned to this CPU (-1: as it is), at this SCHED_FIFO
  // priority (0: as it is), and the process's memory locked (mlockall) so that no page
  // of it is paged out. Where the process may not, the run says so once and goes on;
  // affinity and priority are restored when it ends, the memory stays locked.
  int cpu = -1;
  int priority = 0;
  bool lock_memory = false;
  // Called every progress_every ticks from the ticking thread (e.g. a progress bar).
  std::function<void(Tick done, Tick total)> progress;
  Tick progress_every = 0;
  // Rate groups (rate_group.hpp): run each on its own thread, or inline on the run's
  // thread (same values either way). Automatic: threads when paced, inline otherwise.
  enum class GroupThreads { automatic, inline_, threads };
  GroupThreads group_threads = GroupThreads::automatic;
  // Helper threads for work shared inside a tick (work_share.hpp: the MPC bank's lane
  // groups); paced, helper i runs on CPU helper_cpu + i (-1: any) at the run's priority.
  // The values are the same with any number of helpers.
  int helpers = 0;
  int helper_cpu = -1;
};

// Microsecond histogram: 0.1 µs bins up to 1 ms, then bins 1 % wide up to 10 s (a stall
// is measured, not clipped), and an overflow count beyond. Fixed storage: adding a value
// allocates nothing.
struct LatencyHistogram {
  static constexpr int kFineBins = 10000;     // [0, 1 ms) in 0.1 µs
  static constexpr double kFineEnd = 1000.0;  // µs
  static constexpr double kRatio = 1.01;      // width of a coarse bin, relative
  static constexpr int kCoarseBins = 926;     // [1 ms, 10 s): 1000 * 1.01^926 > 1e7 µs
  static constexpr int kBins = kFineBins + kCoarseBins;
  std::array<std::uint32_t, kBins> bins{};
  std::uint64_t count = 0, overflow = 0;
  double max_us = 0.0, sum_us = 0.0;
  void add(double us);
  double mean() const { return count ? sum_us / static_cast<double>(count) : 0.0; }
  // In µs: the upper edge of the bin holding the p-th percentile (never past the max);
  // +inf when it lies beyond the histogram's 10 s (not a value it measured).
  double percentile(double p) const;
  // Bin i's range [lower_edge(i), lower_edge(i + 1)) in µs.
  static double lower_edge(int i);
};

// One rate group's share of a run (not the base group, which RunStats itself describes).
struct GroupStats {
  std::string name;
  Tick period = 1, latency = 1;
  std::uint64_t ticks = 0;     // its ticks computed and applied
  // Paced: results not there at k + latency (the boundaries held their last values),
  // and ticks not started because the previous one was still computing.
  std::uint64_t overruns = 0, skipped = 0;
  // Of the overruns, those whose own compute (start to end, wall time) took longer than
  // the latency: the others were late because the thread started late or was stopped
  // (a wake-up, another thread, the hypervisor), not because of what it computes.
  std::uint64_t compute_overruns = 0;
  Tick first_overrun_tick = -1, last_overrun_tick = -1;  // base ticks where it happened
  std::uint64_t safe_mode_entries = 0;  // max_overruns late results in a row
  // As fast as possible, threaded: base ticks that waited for this group's result.
  std::uint64_t waits = 0;
  LatencyHistogram compute;    // time of each of its ticks, on the thread that ran it
  // Threaded: from the dispatch of its tick to its thread starting on it (the wake-up).
  LatencyHistogram jitter;
  Tick worst_tick = -1;        // the group tick that took compute.max_us
  bool threaded = false;
};

struct RunStats {
  Tick ticks = 0;
  double wall_s = 0.0;
  LatencyHistogram compute;  // time spent in each tick
  LatencyHistogram jitter;   // real time only: wake-up lateness vs the deadline
  // Real time only. A deadline is the end of a tick's period. deadline_misses counts the
  // deadlines that passed without their tick done: a tick that ends 5.5 periods late
  // missed 6 (the schedule then restarts from that tick's end rather than run the missed
  // ticks back to back). late_ticks counts the ticks that ended after their deadline;
  // compute_overruns those whose own compute took longer than a period (the others were
  // late because they started late: a late wake-up, a slow between-ticks job).
  std::uint64_t deadline_misses = 0;
  std::uint64_t late_ticks = 0;
  std::uint64_t compute_overruns = 0;
  Tick worst_tick = -1;  // the graph's tick whose compute took compute.max_us
  // Minor and major page faults the run's thread took during its ticks (getrusage),
  // not counting what the run did before the first one.
  std::uint64_t page_faults = 0;
  bool realtime = false;
  // The rate groups other than the base group (which the fields above describe).
  std::vector<GroupStats> groups;
  WorkShareStats work_share;  // what the helpers did (RunOptions::helpers)
  // False when a group was late (an overrun, a skipped tick): the values then depend on
  // timing, and a rerun may differ.
  bool reproducible = true;
  std::string summary() const;
};
}  // namespace sotvsa
