// Work sharing inside a tick: an entity splits its compute into independent items that
// the calling thread and the run's helper threads take one at a time (the MPC bank's lane
// groups: one solve, split over two CPUs).
//
// Why results stay bit-identical: an item must read only what the whole job reads and
// write only its own memory, so it computes the same whatever thread runs it and in
// whatever order; run() returns once every item is done. A run with helpers, without,
// fast or paced, gives the same values, and the timing only decides who did what.
//
// Why a tick stays bounded: the calling thread never waits for a helper to start. It takes
// items itself from the first; a helper that wakes late finds fewer or none left. It waits
// only for an item a helper already took (one item's time, unless the helper's CPU stops).
//
//   struct Solve { Bank* bank; void operator()(int i) noexcept { bank->step_item(i); } };
//   Solve solve{&bank};
//   graph.work_share().run(bank.work_items(), solve);
//
// Helpers exist during a run that asks for them (RunOptions::helpers), parked between
// runs. Only the run's own thread shares (the base group's entities); outside a run, on
// another thread (a slow group's) or inside an item, run() does every item itself. No allocation, no lock: a job is an atomic claim counter and a futex wake.
//
// A sleeping helper takes ~10 us to wake on another CPU (a VM's vCPU: p50 10, p99 24 us),
// as long as a light tick's whole job, and an item moved to another CPU finds its data
// in the other cache. So a paced run shares only the jobs it woke the helpers ahead for,
// with its own thread (wake_ahead, before the deadline): the ticks that apply a slow
// group's result (a reference step) and those after a long job (>= 40 us alone: the MPC
// bank's re-planning after a contact switch). The helpers spin until the job comes or the
// time given passes, and sleep again; the light ticks run alone, as without helpers.
#pragma once

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

namespace sotvsa {

struct WorkShareStats {
  std::uint64_t jobs = 0;          // run() calls shared with helpers
  std::uint64_t items = 0;         // their items
  std::uint64_t helper_items = 0;  // of them, done by a helper
  std::uint64_t waits = 0;         // jobs whose caller waited for a helper's item
  double wait_max_us = 0.0;        // the longest such wait
  std::uint64_t woken_ahead = 0;   // paced: ticks the helpers were woken before
};

class WorkShare {
public:
  using Item = void (*)(void* context, int item) noexcept;

  WorkShare() = default;
  WorkShare(const WorkShare&) = delete;
  WorkShare& operator=(const WorkShare&) = delete;
  ~WorkShare();

  // item(context, i) for every i in [0, count), returning when all are done.
  void run(int count, Item item, void* context) noexcept;
  template <class F>
  void run(int count, F& items) noexcept {
    run(count, [](void* c, int i) noexcept { (*static_cast<F*>(c))(i); }, &items);
  }
  int active_helpers() const { return active_.load(std::memory_order_relaxed); }

  // The run's side (Graph::run_loop): `count` helpers take part until end_run, started
  // the first time, placed on CPU cpu + i (cpu < 0: any) at SCHED_FIFO `priority` (0:
  // as they are); the statistics count from begin_run. Which jobs are shared:
  //   paced    those the run woke the helpers ahead for (wake_ahead), the others alone;
  //   fast     those after a job that took this thread kAheadAfterUs or more;
  //   always   every job of two items or more (tests).
  enum class Sharing { paced, fast, always };
  void begin_run(int count, int cpu, int priority, Sharing sharing);
  WorkShareStats end_run() noexcept;
  // Paced runs, from the run's thread before a tick: the last job would have taken this
  // thread alone long enough to be worth a helper (>= kAheadAfterUs), so the next likely
  // does too. Below it a tick fits its period without help (the MPC bank's light ticks:
  // ~20 us), and waking the helpers would take their CPU from the slow groups for nothing.
  bool wants_ahead() const { return last_job_us_ >= kAheadAfterUs; }
  // Wake the helpers now and let them spin for a job until `until_ns` (steady clock).
  void wake_ahead(std::int64_t until_ns) noexcept;
  static constexpr double kAheadAfterUs = 40.0;

private:
  void helper_main(int index) noexcept;
  void take_items() noexcept;

  // A job: the claim counter packs (job number, items taken from the front, items taken
  // from the back). The caller takes from the front, the helpers from the back, so each
  // thread keeps solving the same items tick after tick (their data stays in its cache);
  // the job number makes a helper's claim from a finished job fail.
  static constexpr int kCountBits = 22;  // up to 4M items a job
  static constexpr std::uint64_t kCountMask = (std::uint64_t{1} << kCountBits) - 1;
  static constexpr std::uint64_t kFrontOne = std::uint64_t{1} << kCountBits;
  static constexpr int kJobShift = 2 * kCountBits;
  static int front_of(std::uint64_t c) { return static_cast<int>((c >> kCountBits) & kCountMask); }
  static int back_of(std::uint64_t c) { return static_cast<int>(c & kCountMask); }
  std::atomic<std::uint64_t> claim_{0};
  std::atomic<Item> item_{nullptr};
  std::atomic<void*> context_{nullptr};
  std::atomic<int> count_{0};
  std::atomic<int> helper_done_{0};   // items of this job finished by helpers
  std::atomic<std::uint32_t> epoch_{0};  // +1 per job: what sleeping helpers wait on
  std::atomic<bool> busy_{false};     // a job is going (an item's own run() runs inline)
  std::thread::id owner_;             // the run's thread, the only one that shares
  std::atomic<int> active_{0};        // helpers taking part in this run
  std::atomic<bool> quit_{false};
  std::atomic<std::int64_t> spin_until_ns_{0};  // woken ahead: spin for a job until then
  std::atomic<std::uint32_t> ahead_epoch_{0};    // the epoch a wake_ahead set
  std::uint64_t job_ = 0;
  double last_job_us_ = 0.0;
  Sharing sharing_ = Sharing::fast;
  bool armed_ = false;  // woken ahead for the next job (the run's thread only)
  WorkShareStats stats_;
  std::vector<std::thread> threads_;
};

}  // namespace sotvsa
