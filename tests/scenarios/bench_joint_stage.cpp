// Scenario benchmark of the loop: one 10 kHz tick of a whole joint stage (N joints, each
// VsaMpc + VsaSimulator entities), through the graph as the Lua scenarios build it.
// Compare with bench_vsa's bank of JointLoops (the math alone) for the kernel's share.
#include "joint_stage_bank.hpp"

#include <benchmark/benchmark.h>

static void BM_JointStageTick(benchmark::State& state) {
  sotvsa::Graph graph;
  sotvsa::test::build_joint_stage(graph, static_cast<int>(state.range(0)));
  graph.run(500);  // warm: past the first pulse edge
  for (auto _ : state) graph.step();
  state.counters["joints"] = static_cast<double>(state.range(0));
  state.SetLabel("per tick, pulse train 10 N m");
}
BENCHMARK(BM_JointStageTick)->Arg(1)->Arg(30)->Unit(benchmark::kMicrosecond);
