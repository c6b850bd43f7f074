// Timing of the hierarchical QP (sot/math/hierarchical_qp.hpp) on the whole-body problem
// of issue #15 (hrp2_hqp.hpp: 60 unknowns, 18 equalities, 30 two-sided torque limits and 32
// friction rows, 4 levels) on the HRP-2-sized model of bench_sot (nv = 36, na = 30). Each
// iteration fills the rows from M, b and the Jacobians (the formulation) and
// solves; the cold one forgets the active set first, the warm one alternates between two
// CoM references 1 cm/s^2 apart, as from one tick to the next. Built into bench_sot so that
// BM_WholeBodySolve runs in the same process:
//   bench_sot --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
//
// BM_Constrained{Warm,Cold}: the whole-body stage on it as SotTorqueSolver's constrained
// mode runs it (sot/math/constrained_inverse_dynamics.hpp): unknowns qdd and one 6-D wrench
// per sole (48), 18 equalities, 2 x 17 wrench-cone rows (mu = 0.3, HRP-2's sole), 30
// two-sided torque limits at 0.9 |tau| of the solve without them (>= 10 N m), levels CoM +
// chest, posture, tau = 0; each iteration fills the rows (the formulation) and solves.
// BM_ConstrainedAngularMomentum{Warm,Cold}: the same with the task set, CoM +
// angular momentum (L' = -10 L, the rows of the centroidal momentum matrix Ag) + chest in
// the first task level (9 rows), then posture, tau = 0 (docs/hqp.md sec. 6.5).
#include "hrp2_hqp.hpp"

#include "sot/math/constrained_inverse_dynamics.hpp"

#include <benchmark/benchmark.h>

#include <limits>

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

struct ConstrainedSetup {
  WholeBodyHqp& s = setup();  // the same robot state and task rows
  bool with_momentum;
  ConstrainedInverseDynamics id;
  Eigen::MatrixXd Ag_angular;
  Eigen::Vector3d momentum_drift, momentum_rate_ref;
  explicit ConstrainedSetup(bool angular_momentum = false)
      : with_momentum(angular_momentum), id(s.nv, s.na, 2, {angular_momentum ? 9 : 6, s.na}) {
    if (with_momentum) {  // L = Ag_ang v about the CoM; the task Ag_ang qdd + dAg_ang v = -10 L
      sotvsa::sot::test::Hrp2Standing& r = s.robot;
      Ag_angular = sotvsa::dynamics::centroidal_momentum_matrix(r.model, r.data, r.q, r.v).bottomRows(3);
      const Eigen::Vector3d L = r.data.hg.ang;
      momentum_drift = sotvsa::dynamics::centroidal_momentum_drift(r.model, r.data, r.q, r.v).ang;
      momentum_rate_ref = -10.0 * L;
    }
    for (int k = 0; k < 2; ++k) {
      id.sole(k).J = s.robot.Js.middleRows(6 * k, 6);
      id.sole(k).drift = s.robot.as.segment<6>(6 * k);
    }
    fill_tasks();
    id.solve(s.robot.M, s.robot.b);
    const Eigen::VectorXd tau = id.tau();
    for (int j = 0; j < s.na; ++j) id.torque_upper()(j) = std::max(10.0, 0.9 * std::abs(tau(j)));
    id.torque_lower() = -id.torque_upper();
    id.workspace().reset();
  }
  void fill_tasks() {  // CoM (and angular momentum) and chest in one level, as in hrp2_hqp.hpp
    BoundedTask& t = id.task(0);
    const int c = with_momentum ? 6 : 3;  // the chest's first row
    t.J.topRows(3) = s.tasks.task(0).J;
    t.J.middleRows(c, 3) = s.tasks.task(1).J;
    t.drift.head(3) = s.tasks.task(0).drift;
    t.drift.segment(c, 3) = s.tasks.task(1).drift;
    t.lower.head(3) = s.tasks.task(0).ddx_ref;
    t.lower.segment(c, 3) = s.tasks.task(1).ddx_ref;
    if (with_momentum) {
      t.J.middleRows(3, 3) = Ag_angular;
      t.drift.segment(3, 3) = momentum_drift;
      t.lower.segment(3, 3) = momentum_rate_ref;
    }
    t.upper = t.lower;
    id.task(1).J = s.tasks.task(2).J;
    id.task(1).drift = s.tasks.task(2).drift;
    id.task(1).set_reference(s.tasks.task(2).ddx_ref);
  }
};
ConstrainedSetup& constrained_setup(bool angular_momentum = false) {
  static ConstrainedSetup plain(false), with_momentum(true);
  return angular_momentum ? with_momentum : plain;
}

void label_constrained(benchmark::State& state, const ConstrainedInverseDynamics& id) {
  state.counters["active_ineq"] = id.workspace().active_inequalities(id.problem());
  for (int k = 0; k < id.workspace().level_iterations.size(); ++k)
    state.counters["it" + std::to_string(k)] = id.workspace().level_iterations(k);
  state.SetLabel(to_string(id.status()));
}

void constrained_cold(benchmark::State& state, bool angular_momentum) {
  auto& c = constrained_setup(angular_momentum);
  // the CoM reference of the setup, whichever benchmark ran before (the warm one moves it;
  // at 0.11 the cold solve of the momentum problem takes 60 steps, at 0.1 42)
  c.id.task(0).lower(0) = c.id.task(0).upper(0) = 0.1;
  for (auto _ : state) {
    c.id.workspace().reset();
    c.id.solve(c.s.robot.M, c.s.robot.b);
    benchmark::DoNotOptimize(c.id.tau().data());
  }
  state.counters["iterations"] = c.id.workspace().iterations;
  label_constrained(state, c.id);
}

void constrained_warm(benchmark::State& state, bool angular_momentum) {
  auto& c = constrained_setup(angular_momentum);
  c.id.solve(c.s.robot.M, c.s.robot.b);
  long k = 0, iterations = 0;
  for (auto _ : state) {
    c.id.task(0).lower(0) = c.id.task(0).upper(0) = (k++ & 1) ? 0.11 : 0.1;  // the CoM reference moves
    c.id.solve(c.s.robot.M, c.s.robot.b);
    iterations += c.id.workspace().iterations;
    benchmark::DoNotOptimize(c.id.tau().data());
  }
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(std::max(1L, k));
  label_constrained(state, c.id);
  c.id.task(0).lower(0) = c.id.task(0).upper(0) = 0.1;
}

void BM_ConstrainedCold(benchmark::State& state) { constrained_cold(state, false); }
BENCHMARK(BM_ConstrainedCold)->Unit(benchmark::kMicrosecond);
void BM_ConstrainedWarm(benchmark::State& state) { constrained_warm(state, false); }
BENCHMARK(BM_ConstrainedWarm)->Unit(benchmark::kMicrosecond);
void BM_ConstrainedAngularMomentumCold(benchmark::State& state) { constrained_cold(state, true); }
BENCHMARK(BM_ConstrainedAngularMomentumCold)->Unit(benchmark::kMicrosecond);
void BM_ConstrainedAngularMomentumWarm(benchmark::State& state) { constrained_warm(state, true); }
BENCHMARK(BM_ConstrainedAngularMomentumWarm)->Unit(benchmark::kMicrosecond);

// The torque-rate level (docs/hqp.md sec. 6.14) on, as SotTorqueSolver's default (9.4 N m a
// 1 kHz solve, on_change): the steady warm tick, where it does not engage (one solve and its
// free rows); and a transition at every tick, each solve changing the active set (the
// largest torque's joint limited 20 N m below it, in and out) so that each is the exact
// solve and the rate-bounded second one: the cost of a tick in a transition.
void constrained_rate(benchmark::State& state, bool transition) {
  // the steady tick on the momentum benchmarks' setup; the transitions on their own, so
  // that they leave the others' warm starts alone
  static ConstrainedSetup transitions(true);
  auto& c = transition ? transitions : constrained_setup(true);
  c.id.torque_step().setConstant(9.4);
  c.id.solve(c.s.robot.M, c.s.robot.b);
  Eigen::Index j = 0;
  c.id.tau().cwiseAbs().maxCoeff(&j);
  const double upper = c.id.torque_upper()(j), lower = c.id.torque_lower()(j), tau_j = c.id.tau()(j);
  long k = 0, iterations = 0, engaged = 0, exact_steps = 0;
  for (auto _ : state) {
    const bool odd = (k++ & 1) != 0;
    c.id.task(0).lower(0) = c.id.task(0).upper(0) = odd ? 0.11 : 0.1;  // the CoM reference moves
    if (transition) {
      if (tau_j >= 0) c.id.torque_upper()(j) = odd ? tau_j - 20.0 : upper;
      else c.id.torque_lower()(j) = odd ? tau_j + 20.0 : lower;
    }
    c.id.solve(c.s.robot.M, c.s.robot.b);
    iterations += c.id.workspace().iterations;
    exact_steps += c.id.first_solve_iterations();
    engaged += c.id.rate_engaged() ? 1 : 0;
    benchmark::DoNotOptimize(c.id.tau().data());
  }
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(std::max(1L, k));
  state.counters["engaged"] = static_cast<double>(engaged) / static_cast<double>(std::max(1L, k));
  state.counters["it_exact"] = static_cast<double>(exact_steps) / static_cast<double>(std::max(1L, k));
  label_constrained(state, c.id);
  c.id.torque_upper()(j) = upper;
  c.id.torque_lower()(j) = lower;
  c.id.torque_step().setConstant(std::numeric_limits<double>::infinity());
  c.id.forget_previous_torque();
  c.id.task(0).lower(0) = c.id.task(0).upper(0) = 0.1;
}
void BM_ConstrainedAngularMomentumWarmRateLevel(benchmark::State& state) { constrained_rate(state, false); }
BENCHMARK(BM_ConstrainedAngularMomentumWarmRateLevel)->Unit(benchmark::kMicrosecond);
void BM_ConstrainedAngularMomentumRateTransition(benchmark::State& state) { constrained_rate(state, true); }
BENCHMARK(BM_ConstrainedAngularMomentumRateTransition)->Unit(benchmark::kMicrosecond);

// A transition as the stage meets it (docs/hqp.md sec. 6.17): the largest torque's joint
// limited 20 N m below it in one tick and held there, the torque following at 9.4 N m a
// tick with the exact solve's active set unchanged after the first; once the level lets
// go (the exact optimum one step away), the limit released, the same back. One benchmark
// iteration is both transitions; per_tick: the CPU time per tick over them (every tick of a
// transition, each the exact solve and, but for the last, the bounded one), ticks: ticks
// per iteration, it_exact / it_bounded: the active-set steps of the two solves per tick.
void BM_ConstrainedAngularMomentumRateRamp(benchmark::State& state) {
  static ConstrainedSetup ramps(true);
  auto& c = ramps;
  c.id.torque_step().setConstant(9.4);
  c.id.solve(c.s.robot.M, c.s.robot.b);
  Eigen::Index j = 0;
  c.id.tau().cwiseAbs().maxCoeff(&j);
  const double upper = c.id.torque_upper()(j), lower = c.id.torque_lower()(j), tau_j = c.id.tau()(j);
  long ticks = 0, exact_steps = 0, bounded_steps = 0, engaged = 0, k = 0;
  for (auto _ : state) {
    for (const bool limited : {true, false}) {
      if (tau_j >= 0) c.id.torque_upper()(j) = limited ? tau_j - 20.0 : upper;
      else c.id.torque_lower()(j) = limited ? tau_j + 20.0 : lower;
      for (int tick = 0; tick < 20; ++tick) {  // (3 ticks: 20 N m at 9.4 a tick)
        c.id.task(0).lower(0) = c.id.task(0).upper(0) = (k++ & 1) ? 0.11 : 0.1;  // the CoM reference moves
        c.id.solve(c.s.robot.M, c.s.robot.b);
        ++ticks;
        exact_steps += c.id.first_solve_iterations();
        if (!c.id.rate_engaged()) break;
        ++engaged;
        bounded_steps += c.id.workspace().iterations;
      }
    }
    benchmark::DoNotOptimize(c.id.tau().data());
  }
  const double n = static_cast<double>(std::max(1L, ticks));
  state.counters["per_tick"] = benchmark::Counter(n, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["ticks"] = n / static_cast<double>(std::max<benchmark::IterationCount>(1, state.iterations()));
  state.counters["engaged"] = static_cast<double>(engaged) / n;
  state.counters["it_exact"] = static_cast<double>(exact_steps) / n;
  state.counters["it_bounded"] = static_cast<double>(bounded_steps) / std::max(1.0, static_cast<double>(engaged));
  state.SetLabel(to_string(c.id.status()));
  c.id.torque_upper()(j) = upper;
  c.id.torque_lower()(j) = lower;
  c.id.torque_step().setConstant(std::numeric_limits<double>::infinity());
  c.id.forget_previous_torque();
  c.id.task(0).lower(0) = c.id.task(0).upper(0) = 0.1;
}
BENCHMARK(BM_ConstrainedAngularMomentumRateRamp)->Unit(benchmark::kMicrosecond);

}  // namespace
