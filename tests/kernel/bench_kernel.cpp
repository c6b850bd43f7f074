// Kernel benchmarks: a cached read, the 40-node lattice (changed / unchanged), the same
// lattice 10 to 80 layers deep (time per node: flat if a tick's cost is linear in the
// nodes, growing if it is bound by cache misses), and the scheduler's per-tick overhead. Targets and the dynamic-graph anchors are in the
// kernel issue; the figures go in the report.
//
// Lattice nodes come in two flavours: `Add` (test entity, Input<double>/Output<double>)
// and the std plugin's `Sum` on vector[1] (Eigen::VectorXd of size 1).
#include "test_entities.hpp"

#include <benchmark/benchmark.h>

using namespace sotvsa;
using namespace sotvsa::test;

namespace {

void BM_CachedRead(benchmark::State& state) {
  Graph g;
  auto& src = g.add<TickSource>("src");
  src.out(0);
  for (auto _ : state) benchmark::DoNotOptimize(src.out(0));
}
BENCHMARK(BM_CachedRead);

void BM_CachedReadThroughAnInput(benchmark::State& state) {
  Graph g;
  auto& src = g.add<TickSource>("src");
  auto& s = g.add<Scale>("s");
  g.plug(src.out, s.u);
  s.out(0);
  for (auto _ : state) benchmark::DoNotOptimize(s.u(0));
}
BENCHMARK(BM_CachedReadThroughAnInput);

// `layers` layers x 2 nodes (20 by default: the 40-node lattice); each node sums both
// nodes of the layer before; layer 0 sums the source with itself. `changing`: the source is time-dependent (a new value each tick);
// otherwise it is pure with a constant input (nothing changes from tick to tick).
struct DoubleLattice {
  Graph g;
  Output<double>* top = nullptr;
  explicit DoubleLattice(bool changing, int layers = 20) {
    OutputBase* src;
    if (changing) {
      src = &g.add<TickSource>("src").out;
    } else {
      auto& c = constant_scale(g, "src", 1.0);
      src = &c.out;
    }
    OutputBase* prev[2] = {src, src};
    for (int l = 0; l < layers; ++l) {
      Add* cur[2];
      for (int k = 0; k < 2; ++k) {
        cur[k] = &g.add<Add>("n" + std::to_string(l) + "_" + std::to_string(k));
        g.plug(*prev[0], cur[k]->a);
        g.plug(*prev[1], cur[k]->b);
      }
      prev[0] = &cur[0]->out;
      prev[1] = &cur[1]->out;
    }
    top = static_cast<Output<double>*>(prev[0]);
    other_top = static_cast<Output<double>*>(prev[1]);
  }
  Output<double>* other_top = nullptr;
};

void lattice_double(benchmark::State& state, bool changing) {
  DoubleLattice lat(changing);
  Tick t = 0;
  lat.top->operator()(t);
  for (auto _ : state) {
    ++t;  // a new tick: both top nodes, as a tick with two sinks would read them
    benchmark::DoNotOptimize((*lat.top)(t));
    benchmark::DoNotOptimize((*lat.other_top)(t));
  }
  state.counters["nodes"] = 40;
}
void BM_LatticeDoubleChanged(benchmark::State& s) { lattice_double(s, true); }
void BM_LatticeDoubleUnchanged(benchmark::State& s) { lattice_double(s, false); }
BENCHMARK(BM_LatticeDoubleChanged);
BENCHMARK(BM_LatticeDoubleUnchanged);

// The depth sweep: range(0) layers, 2 nodes each. `per_node` is the time of a tick
// divided by its nodes (what should stay flat with depth).
void lattice_depth(benchmark::State& state, bool changing, bool plans = true) {
  const int layers = static_cast<int>(state.range(0));
  DoubleLattice lat(changing, layers);
  lat.g.set_evaluation_plans(plans);
  Tick t = 0;
  lat.top->operator()(t);
  for (auto _ : state) {
    ++t;
    benchmark::DoNotOptimize((*lat.top)(t));
    benchmark::DoNotOptimize((*lat.other_top)(t));
  }
  const double nodes = 2.0 * layers;
  state.counters["nodes"] = nodes;
  state.counters["per_node"] = benchmark::Counter(nodes, benchmark::Counter::kIsIterationInvariantRate |
                                                             benchmark::Counter::kInvert);
}
void BM_LatticeDepthChanged(benchmark::State& s) { lattice_depth(s, true); }
void BM_LatticeDepthUnchanged(benchmark::State& s) { lattice_depth(s, false); }
BENCHMARK(BM_LatticeDepthChanged)->Arg(10)->Arg(20)->Arg(40)->Arg(80);
BENCHMARK(BM_LatticeDepthUnchanged)->Arg(10)->Arg(20)->Arg(40)->Arg(80);
// The same without evaluation plans (Graph::set_evaluation_plans): the recursive check
// alone, on the packed signal layout.
void BM_LatticeDepthChangedRecursive(benchmark::State& s) { lattice_depth(s, true, false); }
BENCHMARK(BM_LatticeDepthChangedRecursive)->Arg(10)->Arg(20)->Arg(40)->Arg(80);

struct SumLattice {
  Graph g;
  Output<Eigen::VectorXd>* top = nullptr;
  Output<Eigen::VectorXd>* other_top = nullptr;
  explicit SumLattice(bool changing) {
    load_std();
    if (changing) g.create("Sine", "src");
    else g.create("Constant", "src");
    std::string prev[2] = {"src.out", "src.out"};
    for (int l = 0; l < 20; ++l) {
      std::string cur[2];
      for (int k = 0; k < 2; ++k) {
        const std::string name = "n" + std::to_string(l) + "_" + std::to_string(k);
        g.create("Sum", name).set_parameter("size", Value(std::int64_t{1}));
        g.plug(prev[0], name + ".a");
        g.plug(prev[1], name + ".b");
        cur[k] = name + ".out";
      }
      prev[0] = cur[0];
      prev[1] = cur[1];
    }
    top = &output<Eigen::VectorXd>(g, prev[0]);
    other_top = &output<Eigen::VectorXd>(g, prev[1]);
  }
};

void lattice_sum(benchmark::State& state, bool changing) {
  SumLattice lat(changing);
  Tick t = 0;
  (*lat.top)(t);
  for (auto _ : state) {
    ++t;
    benchmark::DoNotOptimize((*lat.top)(t).data());
    benchmark::DoNotOptimize((*lat.other_top)(t).data());
  }
  state.counters["nodes"] = 40;
}
void BM_LatticeSumVec1Changed(benchmark::State& s) { lattice_sum(s, true); }
void BM_LatticeSumVec1Unchanged(benchmark::State& s) { lattice_sum(s, false); }
BENCHMARK(BM_LatticeSumVec1Changed);
BENCHMARK(BM_LatticeSumVec1Unchanged);

// The graph of the per-tick overhead: one trivial sink (a pure signal with a constant
// input, so the tick is a check).
void add_trivial_sink(Graph& g) { g.add_sink(constant_scale(g, "s", 1.0).out); }

// Per-tick overhead of run(n). Each iteration is one tick; run() is called per 1000 ticks.
void BM_SchedulerTickOverhead(benchmark::State& state) {
  Graph g;
  add_trivial_sink(g);
  while (state.KeepRunningBatch(1000)) g.run(1000);
}
BENCHMARK(BM_SchedulerTickOverhead);

// The same through step(): the tick without run()'s clock reads and histograms.
void BM_StepTickOverhead(benchmark::State& state) {
  Graph g;
  add_trivial_sink(g);
  for (auto _ : state) g.step();
}
BENCHMARK(BM_StepTickOverhead);

}  // namespace
