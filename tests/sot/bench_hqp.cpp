// Timing of the hierarchical QP (sot/math/hierarchical_qp.hpp) on the whole-body problem
// of issue #15 (hrp2_hqp.hpp: 60 unknowns, 18 equalities, 30 two-sided torque limits and 32
// friction rows, 4 levels) on the HRP-2-sized model of bench_sot (nv = 36, na = 30). Each
// iteration fills the rows from M, b and the Jacobians (the formulation) and
// solves; the cold one forgets the active set first, the warm one alternates between two
// CoM references 1 cm/s^2 apart, as from one tick to the next. Built into bench_sot so that
// BM_WholeBodySolve runs in the same process:
//   bench_sot --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
#include "hrp2_hqp.hpp"

#include <benchmark/benchmark.h>

#include <string>

namespace {

using namespace sotvsa::sot;
using sotvsa::sot::test::WholeBodyHqp;

WholeBodyHqp& setup() {
  static WholeBodyHqp s;
  return s;
}

void label(benchmark::State& state, const HqpWorkspace& ws) {
  state.counters["iterations"] = ws.iterations;
  state.counters["active_ineq"] = ws.active_inequalities(setup().problem);
  for (int k = 0; k < ws.level_iterations.size(); ++k)
    state.counters["it" + std::to_string(k)] = ws.level_iterations(k);
  state.SetLabel(to_string(ws.status));
}

void BM_HqpWholeBodyCold(benchmark::State& state) {
  auto& s = setup();
  HqpWorkspace ws(s.problem);
  for (auto _ : state) {
    ws.reset();
    s.fill();
    solve_hqp(s.problem, ws);
    benchmark::DoNotOptimize(ws.x.data());
  }
  label(state, ws);
}
BENCHMARK(BM_HqpWholeBodyCold)->Unit(benchmark::kMicrosecond);

void BM_HqpWholeBodyWarm(benchmark::State& state) {
  auto& s = setup();
  HqpWorkspace ws(s.problem);
  s.fill();
  solve_hqp(s.problem, ws);
  long k = 0;
  long iterations = 0;
  for (auto _ : state) {
    auto& ref = s.tasks.task(0).ddx_ref;
    ref(0) = (k++ & 1) ? 0.11 : 0.1;  // the CoM reference moves between ticks
    s.fill();
    solve_hqp(s.problem, ws);
    iterations += ws.iterations;
    benchmark::DoNotOptimize(ws.x.data());
  }
  label(state, ws);
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(std::max(1L, k));
  s.tasks.task(0).ddx_ref(0) = 0.1;
}
BENCHMARK(BM_HqpWholeBodyWarm)->Unit(benchmark::kMicrosecond);

}  // namespace
