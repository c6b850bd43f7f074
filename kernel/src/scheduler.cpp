// The run loop: as fast as possible, or paced in real time, with measurements that
// allocate nothing; and the background run with its between-ticks job queue.
#include "sotvsa/kernel/graph.hpp"

#include "thread_placement.hpp"

#include <malloc.h>
#include <sys/mman.h>
#include <sys/resource.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <exception>
#include <limits>
#include <string>

namespace sotvsa {

double LatencyHistogram::lower_edge(int i) {
  if (i <= kFineBins) return i * (kFineEnd / kFineBins);
  return kFineEnd * std::pow(kRatio, i - kFineBins);
}

void LatencyHistogram::add(double us) {
  ++count;
  sum_us += us;
  if (us > max_us) max_us = us;
  if (!(us >= 0.0)) {  // negative (a clock step) or NaN: the first bin
    bins[0] += 1;
  } else if (us < kFineEnd) {
    bins[static_cast<std::size_t>(us * (kFineBins / kFineEnd))] += 1;
  } else {
    const auto coarse = static_cast<long>(std::log(us / kFineEnd) / std::log(kRatio));
    if (coarse >= kCoarseBins) ++overflow;
    else bins[static_cast<std::size_t>(kFineBins + coarse)] += 1;
  }
}

double LatencyHistogram::percentile(double p) const {
  if (count == 0) return 0.0;
  const auto target = static_cast<std::uint64_t>(std::ceil(p / 100.0 * static_cast<double>(count)));
  std::uint64_t seen = 0;
  for (int i = 0; i < kBins; ++i) {
    seen += bins[static_cast<std::size_t>(i)];
    if (seen >= target) return std::min(lower_edge(i + 1), max_us);  // bin edge, never past the max
  }
  return std::numeric_limits<double>::infinity();  // in the overflow: beyond what was binned
}

namespace {
// A duration in µs for a summary: "> 10 s" where a percentile lies beyond the histogram.
std::string us_text(double us) {
  if (std::isinf(us)) return "> 10 s";
  char b[32];
  std::snprintf(b, sizeof b, "%.1f us", us);
  return b;
}
}  // namespace

std::string RunStats::summary() const {
  char buf[640];
  int n = std::snprintf(buf, sizeof buf, "%lld ticks in %.3f s; tick compute mean %.2f us, p99 %s, max %.1f us",
                        static_cast<long long>(ticks), wall_s, compute.mean(), us_text(compute.percentile(99)).c_str(),
                        compute.max_us);
  if (realtime && n > 0 && n < static_cast<int>(sizeof buf))
    std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n),
                  "; jitter mean %.1f us, p99 %s, max %.1f us; %llu deadline misses (%llu late ticks, %llu compute "
                  "overruns)",
                  jitter.mean(), us_text(jitter.percentile(99)).c_str(), jitter.max_us,
                  static_cast<unsigned long long>(deadline_misses), static_cast<unsigned long long>(late_ticks),
                  static_cast<unsigned long long>(compute_overruns));
  std::string out = buf;
  for (const GroupStats& g : groups) {
    std::snprintf(buf, sizeof buf,
                  "\n  group %s (every %lld ticks, latency %lld, %s): %llu ticks, compute mean %.2f us, p99 %s, max %.1f "
                  "us; %llu overruns (%llu by their compute), %llu skipped; wake-up p99 %s, max %s",
                  g.name.c_str(), static_cast<long long>(g.period), static_cast<long long>(g.latency),
                  g.threaded ? "own thread" : "inline", static_cast<unsigned long long>(g.ticks), g.compute.mean(),
                  us_text(g.compute.percentile(99)).c_str(), g.compute.max_us,
                  static_cast<unsigned long long>(g.overruns), static_cast<unsigned long long>(g.compute_overruns),
                  static_cast<unsigned long long>(g.skipped),
                  g.threaded ? us_text(g.jitter.percentile(99)).c_str() : "-",
                  g.threaded ? us_text(g.jitter.max_us).c_str() : "-");
    out += buf;
  }
  if (work_share.jobs > 0) {
    std::snprintf(buf, sizeof buf,
                  "\n  work shared in %llu jobs: helpers did %llu of %llu items; the run's thread waited for a "
                  "helper's item %llu times, at most %.1f us",
                  static_cast<unsigned long long>(work_share.jobs), static_cast<unsigned long long>(work_share.helper_items),
                  static_cast<unsigned long long>(work_share.items), static_cast<unsigned long long>(work_share.waits),
                  work_share.wait_max_us);
    out += buf;
  }
  if (!reproducible) out += "\n  not reproducible: a rate group was late (its values depended on timing)";
  return out;
}

namespace {
using Clock = std::chrono::steady_clock;
double micros(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

std::int64_t ns_of(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

// Sleeps to spin_us before the deadline, then spins to it. With `helpers`, wakes them
// when it wakes (they spin for the tick's shared job until `helpers_until`).
void sleep_until(Clock::time_point deadline, double spin_us, WorkShare* helpers, Clock::time_point helpers_until) {
  const auto spin_from = deadline - std::chrono::nanoseconds(static_cast<std::int64_t>(spin_us * 1e3));
  if (Clock::now() < spin_from) {
    const std::int64_t ns = ns_of(spin_from);
    timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
    // steady_clock is CLOCK_MONOTONIC on Linux with libstdc++.
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
  if (helpers) helpers->wake_ahead(ns_of(helpers_until));
  while (Clock::now() < deadline) {
  }
}
}  // namespace

RunStats Graph::run(Tick n, const RunOptions& options) {
  if (running()) throw Error("the graph is already running in the background", "graph", "stop() it first");
  prepare();
  stop_requested_ = false;  // request_stop() (e.g. Ctrl-C in the shell) ends this run
  RunStats stats;
  run_loop(n, options, &stop_requested_, stats);
  return stats;
}

void Graph::run_loop(Tick n, const RunOptions& options, const std::atomic<bool>* stop_flag, RunStats& stats) {
  stats = RunStats{};
  if (options.helpers < 0 || options.helpers > 64)
    throw Error("a run's helpers must be between 0 and 64, got " + std::to_string(options.helpers), "graph",
                "helpers = 1 shares the MPC bank's solve with one more CPU; 0 runs it on the run's thread");
  // At one SCHED_FIFO priority on one CPU, a helper spinning for a job would keep the run's
  // thread from waking until it gives up: refused rather than slow.
  if (options.realtime && options.helpers > 0 && options.cpu >= 0 && options.helper_cpu >= 0 &&
      options.cpu >= options.helper_cpu && options.cpu < options.helper_cpu + options.helpers)
    throw Error("a helper would run on the run's own CPU " + std::to_string(options.cpu) + " (helper_cpu = " +
                    std::to_string(options.helper_cpu) + ", helpers = " + std::to_string(options.helpers) + ")",
                "graph", "give the helpers other CPUs, e.g. cpu = 0, helper_cpu = 1");
  stats.realtime = options.realtime;
  run_deadline_misses_ = 0;
  realtime_run_ = options.realtime;
  struct ResetRealtime {  // also when a tick throws: later fast runs must not drop rows
    bool& flag;
    ~ResetRealtime() { flag = false; }
  } reset_realtime{realtime_run_};
  // However the run ends (done, stopped, or a tick that throws), every entity finishes
  // it: tracers flush, so what was recorded is in the file. A run that ends normally
  // reports the first entity's failure to finish (a tracer's write error); one that ends
  // on a tick's error keeps that error and prints the others.
  struct FinishRun {
    std::vector<std::unique_ptr<Entity>>& entities;
    bool finished = false;
    // Every entity finishes; the first failure is returned, the later ones printed.
    std::exception_ptr finish() noexcept {
      finished = true;
      std::exception_ptr first;
      for (auto& e : entities) {
        try {
          e->finish_run();
        } catch (const std::exception& ex) {
          if (first) std::fprintf(stderr, "%s\n", ex.what());
          else first = std::current_exception();
        }
      }
      return first;
    }
    ~FinishRun() {
      if (finished) return;
      if (const std::exception_ptr e = finish()) {  // the tick's error is the one thrown
        try {
          std::rethrow_exception(e);
        } catch (const std::exception& ex) {
          std::fprintf(stderr, "%s\n", ex.what());
        }
      }
    }
  } finish_run{entities_};
  // The rate groups' threads for this run (none when they tick inline); stopped however
  // the run ends, before the entities finish it.
  // The run's own thread, as asked for a paced run; restored when it ends.
  detail::ThreadPlacement placed;
  if (options.realtime && (options.cpu >= 0 || options.priority > 0))
    placed = detail::place_thread(pthread_self(), options.cpu, options.priority, "the run's thread");
  struct RestorePlacement {
    const detail::ThreadPlacement& before;
    ~RestorePlacement() { detail::restore_thread(pthread_self(), before); }
  } restore_placement{placed};
  if (options.realtime && options.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
      std::fprintf(stderr, "note: cannot lock the process's memory (%s: run as root, or raise ulimit -l); pages "
                   "may be paged out\n", std::strerror(errno));
    // Memory freed stays in the heap (never trimmed, never its own mapping): otherwise what
    // one run frees goes back to the system and the next run's set-up faults it in again.
    mallopt(M_TRIM_THRESHOLD, -1);
    mallopt(M_MMAP_MAX, 0);
  }
  if (options.realtime) detail::prefault_stack();
  start_group_threads(options, stats);
  struct StopGroups {
    Graph& g;
    ~StopGroups() { g.stop_group_threads(); }
  } stop_groups{*this};
  // The helpers of work shared inside a tick: at the run's priority when paced.
  work_share_.begin_run(options.helpers, options.realtime ? options.helper_cpu : -1,
                        options.realtime ? options.priority : 0,
                        options.realtime ? WorkShare::Sharing::paced : WorkShare::Sharing::fast);
  struct EndShare {
    WorkShare& w;
    RunStats& stats;
    ~EndShare() { stats.work_share = w.end_run(); }
  } end_share{work_share_, stats};
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(dt_ * 1e9)));
  // The run thread's page faults over its ticks (not the run's set-up before them).
  auto thread_faults = [] {
    rusage u{};
    getrusage(RUSAGE_THREAD, &u);
    return static_cast<std::uint64_t>(u.ru_minflt + u.ru_majflt);
  };
  const std::uint64_t faults_before = thread_faults();
  const auto start = Clock::now();
  auto deadline = start;
  for (Tick i = 0; i < n; ++i) {
    if (stop_flag && stop_flag->load(std::memory_order_relaxed)) break;
    if (options.realtime) {
      // The helpers, woken ahead where the tick's shared job likely pays for them.
      const bool ahead = work_share_.active_helpers() > 0 && (work_share_.wants_ahead() || result_due(now_));
      sleep_until(deadline, options.spin_us, ahead ? &work_share_ : nullptr, deadline + period);
      stats.jitter.add(micros(Clock::now() - deadline));
    }
    const auto t0 = Clock::now();
    try {
      tick_once();
    } catch (const Error& e) {
      stats.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
      throw Error("at tick " + std::to_string(now_) + ": " + e.what_part(), e.where_part(), e.hint_part());
    } catch (const std::exception& e) {
      stats.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
      throw Error("at tick " + std::to_string(now_) + ": " + e.what(), "graph",
                  "an entity threw while computing; the graph stopped before this tick's state update");
    }
    const auto t1 = Clock::now();
    const double compute_us = micros(t1 - t0) - drain_us_;
    if (compute_us > stats.compute.max_us) stats.worst_tick = now_ - 1;
    stats.compute.add(compute_us);
    ++stats.ticks;
    if (options.realtime) {
      deadline += period;
      if (t1 > deadline) {
        // Every deadline that passed before this tick was done: this tick's, and those
        // of the ticks that could not start in time.
        stats.deadline_misses += 1 + static_cast<std::uint64_t>((t1 - deadline) / period);
        ++stats.late_ticks;
        if (t1 - t0 > period) ++stats.compute_overruns;
        run_deadline_misses_ = stats.deadline_misses;
        // More than a period late (a slow shell job, a stall): start again from now
        // rather than run the missed ticks back to back (a burst of commands).
        if (t1 - deadline > period) deadline = t1;
      }
    }
    if (options.progress && options.progress_every > 0 && (i + 1) % options.progress_every == 0)
      options.progress(i + 1, n);
  }
  stats.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  stats.page_faults = thread_faults() - faults_before;
  stop_groups.g.stop_group_threads();
  if (const std::exception_ptr e = finish_run.finish()) std::rethrow_exception(e);
}

// ---- background run -------------------------------------------------------------------------

struct BetweenTicksJob {
  const std::function<void()>* fn;
  bool done = false;
  std::exception_ptr error;

  void run() {
    try {
      (*fn)();
    } catch (...) {
      error = std::current_exception();
    }
    done = true;
  }
};

void Graph::start(Tick n, const RunOptions& options) {
  if (running()) throw Error("the graph is already running", "graph", "stop() it first");
  if (runner_.joinable()) runner_.join();
  prepare();
  stop_requested_ = false;
  running_ = true;
  {
    std::lock_guard<std::mutex> lock(jobs_mutex_);
    last_error_.clear();
  }
  runner_ = std::thread([this, n, options] {
    // An exception leaving a thread's function calls std::terminate: a tick that throws
    // (an entity's check) would kill the whole shell. Catch it, end the run, keep it.
    RunStats stats;  // kept up to the failing tick when a tick throws
    std::string error;
    try {
      run_loop(n, options, &stop_requested_, stats);
    } catch (const std::exception& e) {
      error = e.what();
    } catch (...) {
      error = "unknown exception in a tick";
    }
    std::lock_guard<std::mutex> lock(jobs_mutex_);
    last_stats_ = stats;
    last_error_ = error;
    running_ = false;
    // Jobs queued while the loop was ending run now, still on this thread.
    for (auto* job : jobs_) job->run();
    jobs_.clear();
    pending_ = false;
    jobs_done_.notify_all();
  });
}

void Graph::stop() {
  stop_requested_ = true;
  // Called from the ticking thread itself (a between_ticks job, a progress callback):
  // the flag ends the run after this tick; joining our own thread would throw.
  if (std::this_thread::get_id() == runner_.get_id()) return;
  if (runner_.joinable()) runner_.join();
}

RunStats Graph::last_run_stats() const {
  std::lock_guard<std::mutex> lock(jobs_mutex_);
  return last_stats_;
}

std::string Graph::last_run_error() const {
  std::lock_guard<std::mutex> lock(jobs_mutex_);
  return last_error_;
}

void Graph::between_ticks(const std::function<void()>& fn) {
  std::unique_lock<std::mutex> lock(jobs_mutex_);
  if (!running_ || std::this_thread::get_id() == runner_.get_id()) {
    lock.unlock();
    fn();
    return;
  }
  BetweenTicksJob job{&fn, false, nullptr};
  jobs_.push_back(&job);
  pending_.store(true, std::memory_order_release);
  jobs_done_.wait(lock, [&] { return job.done; });
  if (job.error) std::rethrow_exception(job.error);
}

void Graph::drain_between_ticks() {
  std::lock_guard<std::mutex> lock(jobs_mutex_);
  for (auto* job : jobs_) job->run();
  jobs_.clear();
  pending_.store(false, std::memory_order_release);
  jobs_done_.notify_all();
}

}  // namespace sotvsa
