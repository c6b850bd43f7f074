// One 10 kHz step of the whole-body simulator (HRP-2-sized humanoid, 36 dofs, 8 sole
// corners): standing on both feet under a joint PD, and in flight (no contact point
// touching). Speed is measured here, never asserted in the tests.
#include <benchmark/benchmark.h>

#include "humanoid.hpp"

namespace sotvsa::simulation::test {
namespace {

void BM_StepStanding(benchmark::State& state) {
  WholeBodySimulator sim = humanoid_simulator();
  const Eigen::VectorXd q0 = half_sitting(sim.model(), 0.005);
  sim.set_state(q0, Eigen::VectorXd::Zero(sim.nv()));
  JointPd pd(sim, q0);
  Eigen::VectorXd jq(sim.na()), jv(sim.na()), tau(sim.na());
  for (int s = 0; s < 5000; ++s) {  // land and settle first
    pd.torques(sim, jq, jv, tau);
    sim.step(tau);
  }
  for (auto _ : state) {
    pd.torques(sim, jq, jv, tau);
    sim.step(tau);
    benchmark::DoNotOptimize(sim.v().data());
  }
  if (sim.status() != SimulationStatus::ok) state.SkipWithError("diverged");
}
BENCHMARK(BM_StepStanding);

void BM_StepFlight(benchmark::State& state) {
  WholeBodySimulator sim = humanoid_simulator();
  sim.set_state(half_sitting(sim.model(), 100.0), Eigen::VectorXd::Zero(sim.nv()));
  const Eigen::VectorXd tau = Eigen::VectorXd::Zero(sim.na());
  for (auto _ : state) {
    sim.step(tau);
    benchmark::DoNotOptimize(sim.v().data());
  }
}
BENCHMARK(BM_StepFlight);

void BM_Monitors(benchmark::State& state) {
  WholeBodySimulator sim = humanoid_simulator();
  sim.set_state(half_sitting(sim.model()), Eigen::VectorXd::Zero(sim.nv()));
  for (auto _ : state) benchmark::DoNotOptimize(sim.monitors().total_energy());
}
BENCHMARK(BM_Monitors);

}  // namespace
}  // namespace sotvsa::simulation::test
