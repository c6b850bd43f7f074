// Speed of the joint stage: one DDP iteration, one warm-started MPC tick, and one 10 kHz
// tick of a bank of 30 joints (MPC + plant each), for AwAS and MACCEPA.
//
// Run: build/bench/bench_vsa --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// One DDP iteration: the slope of BM_DdpIterationsWarm over its cap (1, 2, 3). The cold
// benchmarks show the first iteration from zero controls on a 10 N m step, where the
// line search needs several rollouts.
#include "vsa/math/awas_model.hpp"
#include "vsa/math/joint_loop.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/vsa_mpc_bank.hpp"

#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

using namespace sotvsa::vsa;

namespace {

const ActuatorModel& model_for(int which) {
  static const AwasModel awas;
  static const MaccepaModel maccepa;
  return which == 0 ? static_cast<const ActuatorModel&>(awas) : static_cast<const ActuatorModel&>(maccepa);
}

VsaMpcSettings settings_for(const ActuatorModel& model) {
  VsaMpcSettings s;
  s.weights = default_weights(model);
  return s;
}

double mid_x2(const ActuatorModel& m) { return 0.5 * (m.limits().x2_min + m.limits().x2_max); }

// What the DDP benchmarks solve: a 10 N m step from rest at the middle stiffness, over 25
// knots of 0.1 ms.
struct StepProblem {
  explicit StepProblem(const ActuatorModel& model)
      : problem(model, 1e-4), solver(problem, 25), x0(0.0, mid_x2(model), 0.0, 0.0) {
    problem.set_weights(default_weights(model));
    problem.set_reference(10.0, 0.0);
  }
  VsaProblem problem;
  VsaDdpSolver solver;
  Eigen::Vector4d x0;
};

void BM_SolveColdRolloutOnly(benchmark::State& state) {
  StepProblem step(model_for(static_cast<int>(state.range(0))));
  auto& [problem, solver, x0] = step;
  for (auto _ : state) {
    solver.set_controls(Eigen::Vector2d::Zero());
    benchmark::DoNotOptimize(solver.start_solve(x0));
  }
}

void BM_SolveColdOneIteration(benchmark::State& state) {
  StepProblem step(model_for(static_cast<int>(state.range(0))));
  auto& [problem, solver, x0] = step;
  for (auto _ : state) {
    solver.set_controls(Eigen::Vector2d::Zero());
    solver.start_solve(x0);
    benchmark::DoNotOptimize(solver.iterate());
  }
  // One derivative pass, one backward pass and this many rollouts of the line search.
  state.counters["line_search_rollouts"] = benchmark::Counter(solver.statistics().line_search_trials);
}

// DDP iterations from a warm start: solved to convergence for tau* = 10 N m, then the
// reference moves to 10.5 N m and the solve is capped at range(1) iterations with no
// stopping test, from the same stored guess each time. The cost of one iteration is the
// slope between caps 1, 2 and 3 (each: derivatives, backward pass, one rollout for
// alpha = 1, which is accepted here); the intercept is the initial rollout.
void BM_DdpIterationsWarm(benchmark::State& state) {
  StepProblem step(model_for(static_cast<int>(state.range(0))));
  auto& [problem, solver, x0] = step;
  solver.settings().max_iterations = 200;
  solver.settings().expected_decrease_tolerance = 1e-14;
  solver.solve(x0);
  std::array<Eigen::Vector2d, 25> guess;
  for (int t = 0; t < 25; ++t) guess[t] = solver.control(t);
  problem.set_reference(10.5, 0.0);
  solver.settings().max_iterations = static_cast<int>(state.range(1));
  solver.settings().expected_decrease_tolerance = -1.0;  // never "converged": time every iteration
  double rollouts = 0;
  for (auto _ : state) {
    for (int t = 0; t < 25; ++t) solver.set_control(t, guess[t]);
    benchmark::DoNotOptimize(solver.solve(x0).cost);
    rollouts += solver.statistics().line_search_trials;
  }
  state.counters["rollouts_per_solve"] = benchmark::Counter(rollouts / static_cast<double>(state.iterations()));
}

// Warm-started ticks of one MPC following a smooth reference (the A.1 polynomial, its
// slope previewed) with its plant: one benchmark iteration = one 10 kHz tick.
void BM_MpcWarmTick(benchmark::State& state) {
  const ActuatorModel& model = model_for(static_cast<int>(state.range(0)));
  JointLoop loop(model, settings_for(model));
  loop.reset(0.0, mid_x2(model));
  long tick = 0;
  double iterations = 0;
  for (auto _ : state) {
    const double s = static_cast<double>(tick % 1000) / 1000.0;
    const JointSample& out = loop.step(100.0 * (s - 3 * s * s + 2 * s * s * s), NAN, 0.0,
                                       1000.0 * (1 - 6 * s + 6 * s * s));
    iterations += out.iterations;
    ++tick;
  }
  state.counters["iterations_per_tick"] = iterations / static_cast<double>(tick);
}

// 30 joints, half AwAS half MACCEPA, each following a sine of its own amplitude and
// phase, sampled at 200 Hz and held (as the whole-body stage would feed them).
void BM_Bank30Tick(benchmark::State& state) {
  std::vector<std::unique_ptr<JointLoop>> bank;
  for (int j = 0; j < 30; ++j) {
    const ActuatorModel& model = model_for(j % 2);
    bank.push_back(std::make_unique<JointLoop>(model, settings_for(model)));
    bank.back()->reset(0.0, mid_x2(model));
  }
  long tick = 0;
  double iterations = 0;
  for (auto _ : state) {
    const double t_held = static_cast<double>((tick / 50) * 50) * 1e-4;
    for (int j = 0; j < 30; ++j) {
      const double ref = (3.0 + 0.25 * j) * std::sin(2 * M_PI * 2.0 * t_held + 0.2 * j);
      iterations += bank[j]->step(ref).iterations;
    }
    ++tick;
  }
  state.counters["iterations_per_joint_tick"] = iterations / (30.0 * static_cast<double>(tick));
}

// The same 30 joints as BM_Bank30Tick, their MPCs in a VsaMpcBank; each plant is
// stepped with its joint's command. range(0), the bank: 0 = lockstep lanes with the best
// kernel for this CPU (8 groups: 4 + 4 + 4 + 3 of each actuator), 1 = lanes with the
// baseline kernel, 2 = one scalar VsaMpc per joint. range(1), the references: 0 = the
// 200 Hz samples held, as BM_Bank30Tick (a step at every sample: ~20 iterations then);
// 1 = the same samples with a first-order hold, i.e. extrapolated from the last two
// samples with their slope previewed (torque_ref_rate), what a joint stage fed at
// 200 Hz can do without adding delay; 2 = samples at 1 kHz held, what the whole-body
// scripts feed (the SOT at 1 kHz, no slope); 3 = the 1 kHz samples with a first-order
// hold (their `first_order` option).
void BM_Bank30TickBank(benchmark::State& state) {
  std::vector<const ActuatorModel*> models;
  std::vector<VsaMpcSettings> settings;
  std::vector<std::unique_ptr<ActuatorPlant>> plants;
  for (int j = 0; j < 30; ++j) {
    const ActuatorModel& model = model_for(j % 2);
    models.push_back(&model);
    settings.push_back(settings_for(model));
    plants.push_back(std::make_unique<ActuatorPlant>(model, 1e-4));
    plants.back()->reset(0.0, mid_x2(model));
  }
  const LaneInstructionSet isa[3] = {LaneInstructionSet::kBest, LaneInstructionSet::kBaseline,
                                     LaneInstructionSet::kScalar};
  VsaMpcBank bank(models, settings, isa[state.range(0)]);
  const bool first_order_hold = state.range(1) == 1 || state.range(1) == 3;
  const long ticks_per_sample = state.range(1) >= 2 ? 10 : 50;  // 1 kHz or 200 Hz
  std::vector<VsaMpcInput> inputs(30);
  long tick = 0;
  double iterations = 0, passes = 0, mpc_seconds = 0;
  const double period = static_cast<double>(ticks_per_sample) * 1e-4;
  // The references change once per sample (as from a whole-body stage at 200 Hz or
  // 1 kHz): computed then, so the timed tick is the bank and the plants, not std::sin.
  const auto ref = [](int j, double t) { return (3.0 + 0.25 * j) * std::sin(2 * M_PI * 2.0 * t + 0.2 * j); };
  std::vector<double> sample_value(30), sample_slope(30);
  long last_sample = -1;
  for (auto _ : state) {
    const long sample = tick / ticks_per_sample;
    if (sample != last_sample) {
      const double t_held = static_cast<double>(sample) * period;
      for (int j = 0; j < 30; ++j) {
        sample_value[j] = ref(j, t_held);
        sample_slope[j] = (sample_value[j] - ref(j, t_held - period)) / period;
      }
      last_sample = sample;
    }
    const double since = static_cast<double>(tick - sample * ticks_per_sample) * 1e-4;
    for (int j = 0; j < 30; ++j) {
      const PlantOutput& y = plants[j]->output();
      VsaMpcInput& in = inputs[j];
      in.state = y.spring_state;
      in.link_rate = y.q_rate;
      in.link_accel = y.q_accel;
      if (first_order_hold) {
        in.torque_ref = sample_value[j] + sample_slope[j] * since;
        in.torque_ref_rate = sample_slope[j];
      } else {
        in.torque_ref = sample_value[j];
      }
    }
    const auto mpc_start = std::chrono::steady_clock::now();
    bank.step(inputs);
    mpc_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - mpc_start).count();
    passes += bank.group_work().backward_passes;
    for (int j = 0; j < 30; ++j) {
      iterations += bank.output(j).stats.iterations;
      plants[j]->step(bank.output(j).motor_accel, 0.0);
    }
    ++tick;
  }
  state.counters["iterations_per_joint_tick"] = iterations / (30.0 * static_cast<double>(tick));
  // The MPCs alone (the bank's step, without the 30 plants).
  state.counters["mpc_us"] = 1e6 * mpc_seconds / static_cast<double>(tick);
  // Lockstep waste: a group's backward passes per tick against its lanes' iterations.
  if (bank.lane_groups() > 0) {
    state.counters["group_passes_per_tick"] = passes / (bank.lane_groups() * static_cast<double>(tick));
  }
  state.SetLabel(bank.instruction_set());
}

// One lockstep group of 4 joints of one actuator following the A.1 polynomial (its
// slope previewed), each lane a quarter period apart, with their plants: the lanes'
// counterpart of BM_MpcWarmTick (one benchmark iteration = one tick of 4 joints).
void BM_LanesWarmTick(benchmark::State& state) {
  const ActuatorModel& model = model_for(static_cast<int>(state.range(0)));
  std::vector<const ActuatorModel*> models(4, &model);
  std::vector<VsaMpcSettings> settings(4, settings_for(model));
  VsaMpcLanes lanes(models, settings);
  std::vector<ActuatorPlant> plants(4, ActuatorPlant(model, 1e-4));
  for (auto& p : plants) p.reset(0.0, mid_x2(model));
  std::vector<VsaMpcInput> inputs(4);
  long tick = 0;
  double iterations = 0, passes = 0, rollouts = 0;
  for (auto _ : state) {
    for (int l = 0; l < 4; ++l) {
      const double s = static_cast<double>((tick + 250 * l) % 1000) / 1000.0;
      const PlantOutput& y = plants[l].output();
      inputs[l].state = y.spring_state;
      inputs[l].link_rate = y.q_rate;
      inputs[l].link_accel = y.q_accel;
      inputs[l].torque_ref = 100.0 * (s - 3 * s * s + 2 * s * s * s);
      inputs[l].torque_ref_rate = 1000.0 * (1 - 6 * s + 6 * s * s);
    }
    lanes.step(inputs);
    passes += lanes.group_work().backward_passes;
    rollouts += lanes.group_work().rollouts;
    for (int l = 0; l < 4; ++l) {
      iterations += lanes.output(l).stats.iterations;
      plants[l].step(lanes.output(l).motor_accel, 0.0);
    }
    ++tick;
  }
  state.counters["iterations_per_lane_tick"] = iterations / (4.0 * static_cast<double>(tick));
  state.counters["group_passes_per_tick"] = passes / static_cast<double>(tick);
  state.counters["group_rollouts_per_tick"] = rollouts / static_cast<double>(tick);
  state.SetLabel(lanes.instruction_set());
}

// BM_DdpIterationsWarm through the MPC, for one scalar VsaMpc and for a lockstep group
// of 4 (range(0) = 0 / 1), per joint: each lane's plan solved to convergence for
// tau* = 10 + 0.1 l N m seeds every benchmark iteration, whose tick moves the reference
// to 10.5 + 0.1 l N m and runs exactly range(2) iterations (stopping tests off). The
// slope of us_per_joint over range(2) is one DDP iteration of one joint; the intercept is
// the seed's rollout and the MPC's per-tick logic. range(1): the model.
void BM_MpcIterations(benchmark::State& state) {
  const bool lockstep = state.range(0) == 1;
  const ActuatorModel& model = model_for(static_cast<int>(state.range(1)));
  const int joints = lockstep ? VsaMpcLanes::kWidth : 1;
  std::vector<VsaMpcInput> inputs(joints);
  std::vector<std::vector<Eigen::Vector2d>> plans(joints);
  VsaMpcSettings prep = settings_for(model);
  prep.max_iterations = 200;
  prep.expected_decrease_tolerance = 1e-14;
  prep.step_tolerance = 0.0;
  prep.model_agreement_tolerance = 0.0;
  for (int l = 0; l < joints; ++l) {
    inputs[l].state = Eigen::Vector4d(0.0, mid_x2(model), 0.0, 0.0);
    inputs[l].torque_ref = 10.0 + 0.1 * l;
    VsaMpc mpc(model, prep);
    mpc.step(inputs[l]);
    for (int t = 0; t < prep.horizon; ++t) plans[l].push_back(mpc.solver().control(t));
    inputs[l].torque_ref += 0.5;
  }
  VsaMpcSettings timed = prep;
  timed.max_iterations = static_cast<int>(state.range(2));
  timed.expected_decrease_tolerance = -1.0;  // never "converged": every iteration runs
  std::vector<const ActuatorModel*> models(joints, &model);
  std::vector<VsaMpcSettings> settings(joints, timed);
  std::unique_ptr<VsaMpcLanes> lanes;
  std::unique_ptr<VsaMpc> scalar;
  if (lockstep) {
    lanes = std::make_unique<VsaMpcLanes>(models, settings);
  } else {
    scalar = std::make_unique<VsaMpc>(model, timed);
  }
  double rollouts = 0;
  long solves = 0;
  for (auto _ : state) {
    if (lockstep) {
      for (int l = 0; l < joints; ++l) lanes->seed(l, plans[l]);
      lanes->step(inputs);
    } else {
      scalar->seed(plans[0]);
      scalar->step(inputs[0]);
    }
    for (int l = 0; l < joints; ++l) {
      rollouts += (lockstep ? lanes->output(l) : scalar->output()).stats.line_search_trials;
    }
    ++solves;
  }
  state.counters["rollouts_per_solve"] = rollouts / (joints * static_cast<double>(solves));
  state.counters["us_per_joint"] = benchmark::Counter(static_cast<double>(solves) * joints * 1e-6,
                                                      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

}  // namespace

BENCHMARK(BM_SolveColdRolloutOnly)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SolveColdOneIteration)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_DdpIterationsWarm)->ArgsProduct({{0, 1}, {1, 2, 3}})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MpcWarmTick)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LanesWarmTick)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MpcIterations)->ArgsProduct({{0, 1}, {0, 1}, {1, 2, 3}})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Bank30Tick)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Bank30TickBank)->ArgsProduct({{0, 1, 2}, {0, 1, 2, 3}})->Unit(benchmark::kMicrosecond);
