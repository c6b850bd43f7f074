// Scenario benchmark of the loop: one 10 kHz tick of a whole joint stage (N joints, each
// VsaMpc + VsaSimulator entities), through the graph as the Lua scenarios build it.
// BM_JointLoopBank runs the same joints on the same reference as plain C++ JointLoops
// (the math alone, no graph): the difference is the kernel's share of a tick.
// BM_BankStageTick / BM_BankLoop: the same comparison for the lockstep bank entity.
#include "joint_stage_bank.hpp"

#include "vsa/math/actuator_array.hpp"
#include "vsa/math/awas_model.hpp"
#include "vsa/math/joint_loop.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/vsa_mpc_bank.hpp"

#include "sotvsa/kernel/plugin.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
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

// The joint stage as the whole-body scripts build it: one VsaActuatorArray and one
// VsaMpcBank entity for N joints (alternately AwAS and MACCEPA), the links moving along
// prescribed sines (q, q'), each joint tracking a sine torque reference. Through the
// graph, and the same loop in plain C++ (ActuatorArray + VsaMpcBank): the difference is
// the kernel's share of a bank tick.
namespace {
constexpr double kBankDt = 1e-4;
constexpr double kLinkAmplitude = 0.1, kLinkFrequency = 2.0, kTorqueFrequency = 20.0;
double torque_scale(int j) { return 4.0 + 0.5 * (j % 7); }
std::string bank_models(int n) {
  std::string m;
  for (int j = 0; j < n; ++j) m += j % 2 == 0 ? "AwAS " : "MACCEPA ";
  return m;
}
}  // namespace

static void BM_BankStageTick(benchmark::State& state) {
  using sotvsa::Value;
  const int n = static_cast<int>(state.range(0));
  sotvsa::Graph g;
  sotvsa::PluginLoader::instance().load("std");
  sotvsa::PluginLoader::instance().load("vsa");
  const double v_amplitude = kLinkAmplitude * 2.0 * M_PI * kLinkFrequency;
  const auto sine = [&](const char* name, double amplitude, double frequency, double phase) {
    auto& s = g.create("Sine", name);
    s.set_parameter("size", Value(std::int64_t{n}));
    s.set_parameter("amplitude", Value(amplitude));
    s.set_parameter("frequency", Value(frequency));
    s.set_parameter("phase", Value(phase));
  };
  sine("q", kLinkAmplitude, kLinkFrequency, 0.0);
  sine("v", v_amplitude, kLinkFrequency, M_PI / 2);
  sine("wave", 1.0, kTorqueFrequency, 0.0);
  Eigen::VectorXd scale(n);
  for (int j = 0; j < n; ++j) scale[j] = torque_scale(j);
  g.create("Gain", "tau_ref").set_parameter("matrix", Value(Eigen::MatrixXd(scale.asDiagonal())));
  g.plug("wave.out", "tau_ref.u");
  g.create("VsaActuatorArray", "vsa").set_parameter("models", Value(bank_models(n)));
  g.plug("q.out", "vsa.joint_q");
  g.plug("v.out", "vsa.joint_v");
  g.create("VsaMpcBank", "bank").set_parameter("models", Value(bank_models(n)));
  g.plug("tau_ref.out", "bank.tau_ref");
  g.plug("vsa.x", "bank.x");
  g.plug("v.out", "bank.dq");
  g.plug("vsa.ddq", "bank.ddq");
  g.plug("bank.motor_accel", "vsa.motor_accel");
  g.add_sink(g.signal("bank.motor_accel"));
  g.run(500);
  for (auto _ : state) g.run(kTicksPerPeriod);
  state.counters["s_per_tick"] = benchmark::Counter(static_cast<double>(state.iterations()) * kTicksPerPeriod,
                                                     benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetLabel("VsaMpcBank + VsaActuatorArray, through the graph");
}
BENCHMARK(BM_BankStageTick)->Arg(30)->Unit(benchmark::kMillisecond);

static void BM_BankLoop(benchmark::State& state) {
  using namespace sotvsa::vsa;
  const int n = static_cast<int>(state.range(0));
  std::vector<std::unique_ptr<ActuatorModel>> array_models, bank_models_owned;
  std::vector<const ActuatorModel*> models;
  std::vector<VsaMpcSettings> settings(n);
  for (int j = 0; j < n; ++j) {
    const auto make = [&]() -> std::unique_ptr<ActuatorModel> {
      if (j % 2 == 0) return std::make_unique<AwasModel>();
      return std::make_unique<MaccepaModel>();
    };
    array_models.push_back(make());
    bank_models_owned.push_back(make());
    models.push_back(bank_models_owned.back().get());
    settings[j].weights = default_weights(*models.back());
  }
  ActuatorArray array(std::move(array_models), kBankDt);
  VsaMpcBank bank(models, settings);
  const double v_amplitude = kLinkAmplitude * 2.0 * M_PI * kLinkFrequency;
  Eigen::VectorXd q(n), v(n), previous_v(n), u(2 * n);
  for (int j = 0; j < n; ++j) {
    previous_v[j] = v_amplitude;  // the Sine's value at t = 0 (phase pi/2)
    array.reset(j, 0.0, array.nominal_x2(j), 0.0);
  }
  std::vector<VsaMpcInput> inputs(n);
  long tick = 0;
  const auto step = [&] {
    const double t = static_cast<double>(tick++) * kBankDt;
    for (int j = 0; j < n; ++j) {
      q[j] = kLinkAmplitude * std::sin(2 * M_PI * kLinkFrequency * t);
      v[j] = v_amplitude * std::sin(2 * M_PI * kLinkFrequency * t + M_PI / 2);
    }
    array.evaluate(q, v);
    const double wave = std::sin(2 * M_PI * kTorqueFrequency * t);
    for (int j = 0; j < n; ++j) {
      VsaMpcInput& in = inputs[j];
      in.state = array.spring_state().col(j);
      in.torque_ref = torque_scale(j) * wave;
      in.link_rate = v[j];
      in.link_accel = (v[j] - previous_v[j]) / kBankDt;
    }
    bank.step(inputs);
    for (int j = 0; j < n; ++j) u.segment<2>(2 * j) = bank.output(j).motor_accel;
    array.step(u);
    previous_v = v;
  };
  for (int i = 0; i < 500; ++i) step();
  for (auto _ : state) {
    for (int i = 0; i < kTicksPerPeriod; ++i) step();
  }
  state.counters["s_per_tick"] = benchmark::Counter(static_cast<double>(state.iterations()) * kTicksPerPeriod,
                                                     benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetLabel("ActuatorArray + VsaMpcBank, no graph");
}
BENCHMARK(BM_BankLoop)->Arg(30)->Unit(benchmark::kMillisecond);
