// WorkShare: the claim protocol (work_share.hpp) and the helpers' threads.
#include "sotvsa/kernel/work_share.hpp"

#include "thread_placement.hpp"

#include <chrono>
#include <string>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define SOTVSA_CPU_RELAX() _mm_pause()
#else
#define SOTVSA_CPU_RELAX() ((void)0)
#endif

namespace sotvsa {

WorkShare::~WorkShare() {
  quit_.store(true, std::memory_order_release);
  epoch_.fetch_add(1, std::memory_order_release);
  epoch_.notify_all();
  for (std::thread& t : threads_) t.join();
}

void WorkShare::run(int count, Item item, void* context) noexcept {
  if (count <= 0) return;
  if (active_.load(std::memory_order_relaxed) == 0 || count > static_cast<int>(kCountMask) ||
      std::this_thread::get_id() != owner_ || busy_.exchange(true, std::memory_order_acquire)) {
    for (int i = 0; i < count; ++i) item(context, i);
    return;
  }
  const auto started = std::chrono::steady_clock::now();
  const bool share = count > 1 && (sharing_ == Sharing::always || (sharing_ == Sharing::paced && armed_) ||
                                   (sharing_ == Sharing::fast && last_job_us_ >= kAheadAfterUs));
  armed_ = false;
  if (!share) {  // alone, timed: a long job arms the next tick
    for (int i = 0; i < count; ++i) item(context, i);
    last_job_us_ = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - started).count();
    busy_.store(false, std::memory_order_release);
    return;
  }
  // Publish the job: its fields, then the claim counter that names it (release), then
  // wake whoever sleeps (no system call when no helper does).
  item_.store(item, std::memory_order_relaxed);
  context_.store(context, std::memory_order_relaxed);
  count_.store(count, std::memory_order_relaxed);
  helper_done_.store(0, std::memory_order_relaxed);
  claim_.store(++job_ << kJobShift, std::memory_order_release);
  epoch_.fetch_add(1, std::memory_order_release);
  epoch_.notify_all();
  int own = 0;
  for (;;) {
    // The front count goes up by one: item `front` is ours unless the two ends have met.
    const std::uint64_t c = claim_.fetch_add(kFrontOne, std::memory_order_acq_rel);
    const int i = front_of(c);
    if (i + back_of(c) >= count) break;
    item(context, i);
    ++own;
  }
  // Only the items a helper took are left: each is being computed now.
  const int theirs = count - own;
  if (helper_done_.load(std::memory_order_acquire) < theirs) {
    const auto start = std::chrono::steady_clock::now();
    while (helper_done_.load(std::memory_order_acquire) < theirs) SOTVSA_CPU_RELAX();
    const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    ++stats_.waits;
    if (us > stats_.wait_max_us) stats_.wait_max_us = us;
  }
  // What the job would have taken alone (this thread's pace over all the items): the
  // estimate that decides whether the next tick wakes the helpers ahead, the same with
  // and without their help (no ticking between on and off).
  const double wall_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - started).count();
  last_job_us_ = wall_us * static_cast<double>(count) / static_cast<double>(own > 0 ? own : 1);
  ++stats_.jobs;
  stats_.items += static_cast<std::uint64_t>(count);
  stats_.helper_items += static_cast<std::uint64_t>(theirs);
  busy_.store(false, std::memory_order_release);
}

// A helper's share of the job going on: claim items until none is left. A claim read
// from a job that ended meanwhile fails (its job number changed) and is read again.
void WorkShare::take_items() noexcept {
  std::uint64_t claim = claim_.load(std::memory_order_acquire);
  for (;;) {
    const int count = count_.load(std::memory_order_relaxed);
    if (front_of(claim) + back_of(claim) >= count) return;
    const int i = count - 1 - back_of(claim);
    const Item item = item_.load(std::memory_order_relaxed);
    void* const context = context_.load(std::memory_order_relaxed);
    if (!claim_.compare_exchange_weak(claim, claim + 1, std::memory_order_acq_rel, std::memory_order_acquire))
      continue;  // `claim` now holds the current value
    item(context, i);
    helper_done_.fetch_add(1, std::memory_order_release);
    claim = claim_.load(std::memory_order_acquire);
  }
}

namespace {
std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

void WorkShare::helper_main(int index) noexcept {
  detail::prefault_stack();  // its items' stack, touched before the first
  for (;;) {
    // Read the epoch before looking for work: a job published after this read changes it,
    // so the wait below cannot sleep through it.
    const std::uint32_t seen = epoch_.load(std::memory_order_acquire);
    if (quit_.load(std::memory_order_acquire)) return;
    if (index < active_.load(std::memory_order_acquire)) {
      take_items();
      // Woken ahead of a job: spin for it (a new job number in the claim counter).
      const std::uint64_t job = claim_.load(std::memory_order_acquire) >> kJobShift;
      const bool ahead = ahead_epoch_.load(std::memory_order_acquire) == seen;
      const std::int64_t until = ahead ? spin_until_ns_.load(std::memory_order_acquire) : 0;
      bool came = false;
      while (!came && steady_ns() < until && !quit_.load(std::memory_order_relaxed)) {
        for (int k = 0; k < 64 && !came; ++k) {
          came = (claim_.load(std::memory_order_acquire) >> kJobShift) != job;
          if (!came) SOTVSA_CPU_RELAX();
        }
      }
      if (came) {
        take_items();
        continue;  // the epoch moved with that job: look again before sleeping
      }
    }
    epoch_.wait(seen, std::memory_order_acquire);
  }
}

void WorkShare::wake_ahead(std::int64_t until_ns) noexcept {
  if (active_.load(std::memory_order_relaxed) == 0) return;
  spin_until_ns_.store(until_ns, std::memory_order_release);
  // Only the run's thread moves the epoch in a paced run: the next value is known.
  ahead_epoch_.store(epoch_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  epoch_.fetch_add(1, std::memory_order_release);
  epoch_.notify_all();
  armed_ = true;
  ++stats_.woken_ahead;
}

void WorkShare::begin_run(int count, int cpu, int priority, Sharing sharing) {
  stats_ = {};
  last_job_us_ = 0.0;
  sharing_ = sharing;
  armed_ = false;
  owner_ = std::this_thread::get_id();
  spin_until_ns_.store(0, std::memory_order_relaxed);
  while (static_cast<int>(threads_.size()) < count) {
    const int index = static_cast<int>(threads_.size());
    threads_.emplace_back([this, index] { helper_main(index); });
  }
  for (int i = 0; i < count; ++i)
    if (cpu >= 0 || priority > 0)
      detail::place_thread(threads_[static_cast<std::size_t>(i)].native_handle(), cpu >= 0 ? cpu + i : -1, priority,
                           "work-share helper " + std::to_string(i));
  active_.store(count, std::memory_order_release);
}

WorkShareStats WorkShare::end_run() noexcept {
  active_.store(0, std::memory_order_release);
  return stats_;
}

}  // namespace sotvsa
