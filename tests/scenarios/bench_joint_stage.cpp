// Scenario benchmark of the loop: one 10 kHz tick of a whole joint stage (N joints, each
// VsaMpc + VsaSimulator entities), through the graph as the Lua scenarios build it.
// BM_JointLoopBank runs the same joints on the same reference as plain C++ JointLoops
// (the math alone, no graph): the difference is the kernel's share of a tick.
#include "joint_stage_bank.hpp"

#include "vsa/math/awas_model.hpp"
#include "vsa/math/joint_loop.hpp"
#include "vsa/math/maccepa_model.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

constexpr int kTicksPerPeriod = 400;

static void BM_JointStageTick(benchmark::State& state) {
  sotvsa::Graph graph;
  sotvsa::test::build_joint_stage(graph, static_cast<int>(state.range(0)));
  graph.run(500);  // warm: past the first pulse edge
  // One benchmark iteration = one pulse period (400 ticks, both edges), so that the two
  // benchmarks average the same mix of quiet and stepping ticks.
  for (auto _ : state) graph.run(kTicksPerPeriod);
  state.counters["joints"] = static_cast<double>(state.range(0));
  state.counters["s_per_tick"] = benchmark::Counter(static_cast<double>(state.iterations()) * kTicksPerPeriod,
                                                     benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetLabel("pulse train 10 N m, through the graph");
}
BENCHMARK(BM_JointStageTick)->Arg(1)->Arg(30)->Unit(benchmark::kMillisecond);

// The same bank without the graph: JointLoop (VsaMpc + ActuatorPlant) per joint, the same
// 10 N m pulse train (20 ms on every 40 ms from 5 ms, PulseTrain's defaults), the same
// warm-up.
static void BM_JointLoopBank(benchmark::State& state) {
  using namespace sotvsa::vsa;
  static const AwasModel awas;
  static const MaccepaModel maccepa;
  std::vector<std::unique_ptr<JointLoop>> bank;
  for (int i = 0; i < state.range(0); ++i) {
    const ActuatorModel& model = i % 2 == 0 ? static_cast<const ActuatorModel&>(awas) : maccepa;
    VsaMpcSettings settings;
    settings.weights = default_weights(model);
    bank.push_back(std::make_unique<JointLoop>(model, settings));
    bank.back()->reset(0.0, 0.5 * (model.limits().x2_min + model.limits().x2_max));
  }
  long tick = 0;
  const auto step = [&] {
    const double t = static_cast<double>(tick++) * 1e-4;
    const double ref = t >= 0.005 && std::fmod(t - 0.005, 0.04) < 0.02 ? 10.0 : 0.0;
    for (auto& joint : bank) joint->step(ref);
  };
  for (int i = 0; i < 500; ++i) step();
  for (auto _ : state) {
    for (int i = 0; i < kTicksPerPeriod; ++i) step();
  }
  state.counters["joints"] = static_cast<double>(state.range(0));
  state.counters["s_per_tick"] = benchmark::Counter(static_cast<double>(state.iterations()) * kTicksPerPeriod,
                                                     benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetLabel("pulse train 10 N m, no graph");
}
BENCHMARK(BM_JointLoopBank)->Arg(1)->Arg(30)->Unit(benchmark::kMillisecond);
