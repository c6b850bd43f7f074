// Timing of one whole-body solve on the HRP-2-sized model (nv = 36, na = 30) in
// half-sitting on both feet (12 contact rows), tasks CoM (3), chest orientation (3),
// posture (30): ContactDynamics alone, then the full solve per metric. The rigid-body
// quantities (M, b, Jacobians) are computed once outside the timing: they are the dynamics
// library's (bench_dynamics).
//
//   bench_sot --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include "hrp2_standing.hpp"

#include <benchmark/benchmark.h>

#include <random>

namespace {

using namespace sotvsa::sot;

struct Setup {
  test::Hrp2Standing robot;
  Setup() {
    std::mt19937 rng(1);
    std::normal_distribution<double> n(0.0, 0.2);
    for (int k = 0; k < robot.nv; ++k) robot.v(k) = n(rng);
    robot.update();
  }
};
Setup& setup() {
  static Setup s;
  return s;
}

void BM_ContactDynamics(benchmark::State& state) {
  auto& r = setup().robot;
  ContactDynamics cd(r.nv, r.na, 12);
  for (auto _ : state) {
    cd.compute(r.M, r.b, r.Js, r.as);
    benchmark::DoNotOptimize(cd.B().data());
  }
}
BENCHMARK(BM_ContactDynamics)->Unit(benchmark::kMicrosecond);

void BM_WholeBodySolve(benchmark::State& state) {
  auto& r = setup().robot;
  HierarchySettings hs;
  hs.metric = static_cast<Metric>(state.range(0));
  WholeBodyInverseDynamics id(r.nv, r.na, 12, {3, 3, r.na}, hs);
  r.fill_tasks(id, Eigen::Vector3d(0.1, 0.0, 0.3), r.R_chest);
  for (auto _ : state) {
    id.solve(r.M, r.b, r.Js, r.as);
    benchmark::DoNotOptimize(id.tau().data());
  }
  state.SetLabel(hs.metric == Metric::moore_penrose ? "moore_penrose" : "support_consistent");
}
BENCHMARK(BM_WholeBodySolve)
    ->Arg(static_cast<int>(Metric::moore_penrose))
    ->Arg(static_cast<int>(Metric::support_consistent))
    ->Unit(benchmark::kMicrosecond);

}  // namespace
