// One inverse-compliance solve at na = 30 (nv = 36): three tasks (6-D foot, 6-D, 3-D),
// one foot (bounded cascade or unbounded hierarchy) or two feet (LM). Speed is measured
// here, never asserted in tests.
#include "compliance_references.hpp"

#include "compliance/math/compliance_solver.hpp"

#include <benchmark/benchmark.h>

namespace {

using namespace compliance_test;
using namespace sotvsa::compliance;

void solve(benchmark::State& state, int ns, bool bounded) {
  constexpr int na = 30, nv = 36;
  std::mt19937 rng(51);
  const MatrixXd JS = random_matrix(ns, nv, rng);
  std::vector<MatrixXd> J, targets;
  for (int m : {6, 6, 3}) {
    J.push_back(random_matrix(m, nv, rng));
    targets.push_back(random_psd(m, rng, 0.05));
  }
  ComplianceSettings s;
  s.bounded = bounded;
  ComplianceSolver solver(nv, na, ns, {TaskVech(6, six_d_scaling(0.2), MatrixXd::Ones(6, 6)), TaskVech(6), TaskVech(3)}, s);
  solver.set_bounds(VectorXd::Constant(na, 1e-4), VectorXd::Constant(na, 1e-1));
  const std::vector<const MatrixXd*> Jp = {&J[0], &J[1], &J[2]}, gp = {&targets[0], &targets[1], &targets[2]};
  for (auto _ : state) {
    benchmark::DoNotOptimize(solver.solve(JS, Jp, gp));
    benchmark::DoNotOptimize(solver.compliance().data());
  }
  if (ns > 6) state.counters["lm_iterations"] = solver.hyperstatic_iterations();
}

void BM_OneFootBounded(benchmark::State& s) { solve(s, 6, true); }
void BM_OneFootUnbounded(benchmark::State& s) { solve(s, 6, false); }
void BM_TwoFeetBounded(benchmark::State& s) { solve(s, 12, true); }
BENCHMARK(BM_OneFootBounded)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OneFootUnbounded)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_TwoFeetBounded)->Unit(benchmark::kMillisecond);

}  // namespace
