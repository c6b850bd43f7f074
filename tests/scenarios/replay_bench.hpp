// What the replay benchmarks share (bench_jump_fast_tick, bench_balance_base_tick): a run
// recorded through the shell, the fast group replayed alone and timed from the graph's
// tick hooks, checked bit for bit against the recording.
#pragma once

#include "lua_shell.hpp"

#include <sotvsa/kernel/graph.hpp>
#include <sotvsa/kernel/signal.hpp>

#include <Eigen/Core>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <numeric>
#include <string>
#include <vector>

namespace sotvsa::bench {

constexpr int kJoints = 30;    // the HRP-2's actuated joints, one VSA each
constexpr long kWarmUp = 100;  // ticks (10 ms) after the joint stage is built, left out of the figures

// Microseconds on `clock` (CLOCK_THREAD_CPUTIME_ID: the calling thread's CPU time).
inline double now_us(clockid_t clock = CLOCK_MONOTONIC) {
  timespec ts;
  clock_gettime(clock, &ts);
  return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}

// A vector output's value as its last compute left it (read in a tick hook: no compute).
inline const Eigen::VectorXd& cached(Graph& g, const char* entity, const char* signal) {
  return static_cast<const Output<Eigen::VectorXd>*>(g.find(entity)->find_signal(signal))->cached();
}

// The value at fraction p of the sorted samples (nearest rank).
inline double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

// The replayed torques are the recorded ones, bit for bit.
inline bool same_bits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

// Builds the replay's graph with the Lua chunk `build`. False, the benchmark skipped with
// the reason, when the chunk fails or leaves the graph at another tick than the recording's
// first (`start`: the recorded run is `run`, e.g. "the jump's").
inline bool build_replay(benchmark::State& state, LuaShell& shell, const Graph& graph, const std::string& build,
                         Tick start, const std::string& run) {
  if (!shell.run_chunk(build)) {
    state.SkipWithError("building the replay failed (its error is above)");
    return false;
  }
  if (graph.now() != start) {
    state.SkipWithError(("the replay's joint stage starts at another tick than " + run).c_str());
    return false;
  }
  return true;
}

// Counts a tick whose replayed torques (tau, at tick t) are not the recorded ones (want);
// with BENCH_DEBUG set, the first such tick is printed.
inline void count_mismatch(const Eigen::VectorXd& tau, const Eigen::VectorXd& want, Tick t, Tick start,
                           long& mismatches) noexcept {
  const bool differs = !same_bits(tau, want);
  if (differs && mismatches == 0 && std::getenv("BENCH_DEBUG"))
    std::fprintf(stderr, "first mismatch at tick %ld (%ld after start): %.17g vs %.17g\n", static_cast<long>(t),
                 static_cast<long>(t - start), tau[0], want[0]);
  mismatches += differs;
}

// Every repetition does the same work tick by tick (the replay is the same run), so what
// one tick took at least over the repetitions (its floor) is its compute, without the
// preemptions, interrupts and hypervisor steals of a loaded machine.
inline void lower_floor(std::vector<double>& floor, const std::vector<double>& tick_us) {
  if (floor.empty()) floor.assign(tick_us.size(), 1e300);
  for (std::size_t i = 0; i < floor.size() && i < tick_us.size(); ++i) floor[i] = std::min(floor[i], tick_us[i]);
}

// The spread of per-tick times [us] over the steady ticks, the first of them tick `first`
// (10 kHz): mean, median, p99, p999, worst, and the simulated time of the worst [s].
struct TickSpread {
  double mean = 0, median = 0, p99 = 0, p999 = 0, worst = 0, worst_at_s = 0;
};
inline TickSpread spread_of(const std::vector<double>& us, Tick first) {
  TickSpread s;
  s.mean = std::accumulate(us.begin(), us.end(), 0.0) / static_cast<double>(us.size());
  s.median = percentile(us, 0.5);
  s.p99 = percentile(us, 0.99);
  s.p999 = percentile(us, 0.999);
  const auto at = std::max_element(us.begin(), us.end());
  s.worst = *at;
  s.worst_at_s = static_cast<double>(first + (at - us.begin())) * 1e-4;
  return s;
}

// The spread as the counters <prefix>mean_us, _median_us, _p99_us, _p999_us, _worst_us and
// _worst_at_s (prefix "" for the tick's wall time).
inline void set_counters(benchmark::State& state, const std::string& prefix, const TickSpread& s) {
  state.counters[prefix + "mean_us"] = s.mean;
  state.counters[prefix + "median_us"] = s.median;
  state.counters[prefix + "p99_us"] = s.p99;
  state.counters[prefix + "p999_us"] = s.p999;
  state.counters[prefix + "worst_us"] = s.worst;
  state.counters[prefix + "worst_at_s"] = s.worst_at_s;
}

// identical (1: every tick of the replay was the recorded run bit for bit) and load1 (the
// load average: how busy the machine was).
inline void set_run_counters(benchmark::State& state, long mismatches) {
  double load[1] = {0};
  getloadavg(load, 1);
  state.counters["identical"] = mismatches == 0 ? 1.0 : 0.0;
  state.counters["load1"] = load[0];
}

}  // namespace sotvsa::bench
