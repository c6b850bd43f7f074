// What the replay benchmarks share (bench_jump_fast_tick, bench_balance_base_tick): a run
// recorded through the shell, the fast group replayed alone and timed from the graph's
// tick hooks, checked bit for bit against the recording.
#pragma once

#include <sotvsa/kernel/graph.hpp>
#include <sotvsa/kernel/signal.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <ctime>
#include <vector>

namespace sotvsa::bench {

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

}  // namespace sotvsa::bench
