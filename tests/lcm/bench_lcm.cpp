// What the LcmPublisher adds to a tick, per published signal (target <= 100 ns).
//
// Figures are CPU time of the ticking thread; on a shared machine the wall time is noisier.
//
// BM_PublisherSample/N: the publisher's sample phase alone, publishing N signals (Sine
// generators of 6 elements, already computed at the tick, as they are when something
// else reads them): reading the clock, taking a ring slot, copying N x 6 doubles. The
// counter ns_per_signal is the time per call divided by N.
// BM_Tick/N/0 and BM_Tick/N/1: a whole tick of a graph of N such generators (as sinks)
// without and with a publisher of all N; the difference divided by N is the same figure
// measured end to end.
// Every 1000 iterations the timer pauses while the writer thread empties the ring, so
// that the figures are the tick's own cost, not waiting for the writer (it encodes and
// sends on another thread; with two cores shared it competes for CPU all the same).
#include "lcm_test_support.hpp"

#include <benchmark/benchmark.h>

using namespace sotvsa;
using namespace sotvsa::lcm;
using namespace sotvsa::lcm::test;

namespace {

struct BenchGraph {
  Graph g;
  Entity* pub = nullptr;
  explicit BenchGraph(int n, bool publish) {
    register_classes();
    if (publish) {
      pub = &g.create("LcmPublisher", "pub");
      pub->set_parameter("url", Value(std::string("memq://")));
    }
    for (int i = 0; i < n; ++i) {
      const std::string name = "sine" + std::to_string(i);
      Entity& s = g.create("Sine", name);
      s.set_parameter("size", Value(std::int64_t{6}));
      g.add_sink(g.signal(name + ".out"));
      if (pub) pub->call("publish", {Value(name + ".out"), Value("BENCH_" + std::to_string(i))});
    }
    g.prepare();
    for (int i = 0; i < 100; ++i) g.step();
    flush();
  }
  void flush() {
    if (pub) pub->call("flush", {});
  }
};

void BM_PublisherSample(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  BenchGraph bg(n, true);
  Graph& g = bg.g;
  // The sinks of tick t are computed once, outside the timing (they are not the
  // publisher's cost); sampling the same tick again reads the same cached values, as
  // the sample phase of a real tick does after its sinks.
  const Tick t = g.now();
  for (SignalBase* s : g.sinks()) static_cast<OutputBase*>(s)->refresh(t);
  std::int64_t i = 0;
  for (auto _ : state) {
    bg.pub->sample(t);
    if (++i % 1000 == 0) {
      state.PauseTiming();
      bg.flush();
      state.ResumeTiming();
    }
  }
  state.counters["ns_per_signal"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * n, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["dropped"] = static_cast<double>(command_int(*bg.pub, "dropped"));
}

void BM_Tick(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  BenchGraph bg(n, state.range(1) != 0);
  std::int64_t i = 0;
  for (auto _ : state) {
    bg.g.step();
    if (++i % 1000 == 0) {
      state.PauseTiming();
      bg.flush();
      state.ResumeTiming();
    }
  }
  if (bg.pub) state.counters["dropped"] = static_cast<double>(command_int(*bg.pub, "dropped"));
}

}  // namespace

BENCHMARK(BM_PublisherSample)->Arg(1)->Arg(4)->Arg(16)->Arg(64)->Unit(benchmark::kNanosecond);
BENCHMARK(BM_Tick)->ArgsProduct({{1, 4, 16, 64}, {0, 1}})->Unit(benchmark::kNanosecond);
