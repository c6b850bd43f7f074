// The VsaMpcBank entity: the joint stage of a robot as one entity over vsa::VsaMpcBank,
// wired to a VsaActuatorArray through their stacked signals.
//
// The graph is the C++ loop (array -> bank -> array, the order VsaActuatorArray's header
// gives) to rounding; bad inputs are refused when plugged or fault only the joints they
// reach, with finite outputs; a steady tick allocates nothing.
#include <gtest/gtest.h>

#include "vsa/math/actuator_array.hpp"
#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/vsa_mpc_bank.hpp"

#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include "allocation_counter.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <sstream>

namespace sotvsa::vsa {
namespace {

using Eigen::VectorXd;
using sotvsa::Value;

const char* const kModels = "AwAS MACCEPA AwAS AwAS MACCEPA";
constexpr int kJoints = 5;
// The graph's generators, written out for the C++ loop: element j of Sine's out at tick k
// is offset + amplitude sin(2 pi f k dt + phase) (std generators.cpp), then a diagonal Gain.
constexpr double kDt = 1e-4;
constexpr double kQOffset = 0.2, kQAmplitude = 0.1, kQFrequency = 2.0;
constexpr double kTorqueFrequency = 20.0;
const double kTorqueScale[kJoints] = {20.0, 8.0, -15.0, 10.0, -5.0};
const double kStiffnessRef[kJoints] = {NAN, NAN, 500.0, NAN, NAN};  // joint 2 tracks a stiffness

double sine(double offset, double amplitude, double frequency, double phase, long k) {
  return offset + amplitude * std::sin(2.0 * std::numbers::pi * frequency * (static_cast<double>(k) * kDt) + phase);
}

std::unique_ptr<ActuatorModel> model_named(const std::string& name) {
  if (name == "MACCEPA") return std::make_unique<MaccepaModel>();
  return std::make_unique<AwasModel>();
}
std::vector<std::string> model_names() {
  std::istringstream in(kModels);
  std::vector<std::string> names;
  for (std::string w; in >> w;) names.push_back(w);
  return names;
}

template <class T>
T read(Graph& g, const std::string& signal) {
  return std::get<T>(g.signal(signal).value_at(g.now()));
}

// The 5-joint loop: link motion from Sines (q, q'), torque references from a Sine through
// a diagonal Gain, the array's springs, the bank's MPCs.
struct BankLoop {
  Graph g;
  BankLoop() {
    PluginLoader::instance().load("std");
    PluginLoader::instance().load("vsa");
    const double v_amplitude = kQAmplitude * 2.0 * std::numbers::pi * kQFrequency;
    auto sine_entity = [&](const char* name, double offset, double amplitude, double frequency, double phase) {
      auto& s = g.create("Sine", name);
      s.set_parameter("size", Value(std::int64_t{kJoints}));
      s.set_parameter("offset", Value(offset));
      s.set_parameter("amplitude", Value(amplitude));
      s.set_parameter("frequency", Value(frequency));
      s.set_parameter("phase", Value(phase));
    };
    sine_entity("q", kQOffset, kQAmplitude, kQFrequency, 0.0);
    sine_entity("v", 0.0, v_amplitude, kQFrequency, std::numbers::pi / 2);
    sine_entity("wave", 0.0, 1.0, kTorqueFrequency, 0.0);
    g.create("Gain", "tau_ref")
        .set_parameter("matrix", Value(Eigen::MatrixXd(Eigen::Map<const VectorXd>(kTorqueScale, kJoints).asDiagonal())));
    g.plug("wave.out", "tau_ref.u");
    auto& vsa = g.create("VsaActuatorArray", "vsa");
    vsa.set_parameter("models", Value(std::string(kModels)));
    g.plug("q.out", "vsa.joint_q");
    g.plug("v.out", "vsa.joint_v");
    vsa.call("reset", {});
    g.create("VsaMpcBank", "bank").set_parameter("models", Value(std::string(kModels)));
    g.plug("tau_ref.out", "bank.tau_ref");
    g.plug("vsa.x", "bank.x");
    g.plug("v.out", "bank.dq");
    g.plug("vsa.ddq", "bank.ddq");
    g.plug("bank.motor_accel", "vsa.motor_accel");
    g.set_constant(g.signal("bank.K_ref"), Value(VectorXd(Eigen::Map<const VectorXd>(kStiffnessRef, kJoints))));
    g.add_sink(g.signal("bank.motor_accel"));
  }
};

TEST(VsaMpcBankEntity, TheGraphIsTheCppLoopOfAnArrayAndABank) {
  BankLoop loop;
  Graph& g = loop.g;
  // The per-joint command inputs are ignored while the stacked one is plugged.
  g.set_constant(g.signal("vsa.motor_accel_0"), Value(VectorXd(Eigen::Vector2d(1e3, 1.0))));

  // The same loop in C++: ActuatorArray, then VsaMpcBank with the entity's settings.
  const std::vector<std::string> names = model_names();
  std::vector<std::unique_ptr<ActuatorModel>> array_models, bank_models;
  for (const std::string& n : names) {
    array_models.push_back(model_named(n));
    bank_models.push_back(model_named(n));
  }
  ActuatorArray array(std::move(array_models), kDt);
  std::vector<const ActuatorModel*> pointers;
  std::vector<VsaMpcSettings> settings(kJoints);
  for (int j = 0; j < kJoints; ++j) {
    const ActuatorModel& m = *bank_models[j];
    pointers.push_back(&m);
    settings[j].dt = kDt;
    settings[j].weights = default_weights(m, 1000.0);
  }
  VsaMpcBank bank(pointers, settings);
  for (int j = 0; j < kJoints; ++j) {
    if (!std::isfinite(kStiffnessRef[j])) continue;
    const ActuatorLimits& l = bank_models[j]->limits();
    const double k0 = bank_models[j]->stiffness(0.0, 0.5 * (l.x2_min + l.x2_max));
    bank.set_stiffness_weights(j, 10.0 / (k0 * k0), 100.0 / (k0 * k0));  // the entity's default w_K
  }
  const double v_amplitude = kQAmplitude * 2.0 * std::numbers::pi * kQFrequency;
  VectorXd q(kJoints), v(kJoints), previous_v(kJoints), u(2 * kJoints);
  for (int j = 0; j < kJoints; ++j) {
    q[j] = sine(kQOffset, kQAmplitude, kQFrequency, 0.0, 0);
    previous_v[j] = sine(0.0, v_amplitude, kQFrequency, std::numbers::pi / 2, 0);
    array.reset(j, 0.0, array.nominal_x2(j), q[j]);
  }
  std::vector<VsaMpcInput> inputs(kJoints);

  const int ticks = 500;
  double worst_u = 0.0, worst_pred = 0.0, worst_ddq = 0.0, peak_u = 0.0, sq_error = 0.0;
  int faults = 0, iteration_mismatches = 0, group_passes = 0;
  for (long k = 0; k < ticks; ++k) {
    for (int j = 0; j < kJoints; ++j) {
      q[j] = sine(kQOffset, kQAmplitude, kQFrequency, 0.0, k);
      v[j] = sine(0.0, v_amplitude, kQFrequency, std::numbers::pi / 2, k);
    }
    array.evaluate(q, v);
    for (int j = 0; j < kJoints; ++j) {
      VsaMpcInput& in = inputs[j];
      in.state = array.spring_state().col(j);
      in.torque_ref = kTorqueScale[j] * sine(0.0, 1.0, kTorqueFrequency, 0.0, k);
      in.stiffness_ref = kStiffnessRef[j];
      in.link_rate = v[j];
      const double a = (v[j] - previous_v[j]) / kDt;
      in.link_accel = std::isfinite(a) ? a : 0.0;
      sq_error += std::pow(array.torque()[j] - in.torque_ref, 2);
    }
    bank.step(inputs);
    for (int j = 0; j < kJoints; ++j) u.segment<2>(2 * j) = bank.output(j).motor_accel;

    const VectorXd u_graph = read<VectorXd>(g, "bank.motor_accel");
    const VectorXd tau_pred = read<VectorXd>(g, "bank.tau_pred");
    const VectorXd ddq = read<VectorXd>(g, "vsa.ddq");
    const VectorXd iterations = read<VectorXd>(g, "bank.iterations");
    iteration_mismatches += read<VectorXd>(g, "bank.group_passes")[0] != bank.group_work().backward_passes;
    group_passes += bank.group_work().backward_passes;
    for (int j = 0; j < kJoints; ++j) {
      worst_pred = std::max(worst_pred, std::abs(tau_pred[j] - bank.output(j).predicted_torque));
      worst_ddq = std::max(worst_ddq, std::abs(ddq[j] - read<VectorXd>(g, "vsa.ddq_" + std::to_string(j))[0]));
      iteration_mismatches += iterations[j] != bank.output(j).stats.iterations ||
                              read<VectorXd>(g, "bank.iterations_" + std::to_string(j))[0] != iterations[j];
      worst_ddq = std::max(worst_ddq, std::abs(ddq[j] - inputs[j].link_accel));
    }
    worst_u = std::max(worst_u, (u_graph - u).lpNorm<Eigen::Infinity>());
    peak_u = std::max(peak_u, u.lpNorm<Eigen::Infinity>());
    faults += read<bool>(g, "bank.fault");
    g.step();
    array.step(u);
    previous_v = v;
  }
  std::printf("    graph vs C++ loop over %d ticks: |motor_accel - C++| %.1e (peak |motor_accel| %.0f), |tau_pred - C++| "
              "%.1e, |ddq - C++| %.1e; torque RMS error %.3f N m; %s\n", ticks, worst_u, peak_u, worst_pred, worst_ddq,
              std::sqrt(sq_error / (ticks * kJoints)),
              std::get<std::string>(*g.entity("bank").call("layout", {})).c_str());
  EXPECT_GT(peak_u, 10.0) << "the references must move the motors";
  EXPECT_LT(worst_u, 1e-12);
  EXPECT_LT(worst_pred, 1e-12);
  EXPECT_LT(worst_ddq, 1e-12);
  EXPECT_EQ(iteration_mismatches, 0);
  EXPECT_GE(group_passes, ticks);  // at least the first step of every tick in some group
  EXPECT_EQ(faults, 0);
}

void expect_refusal(const std::function<void()>& action, std::initializer_list<const char*> must_name) {
  try {
    action();
    ADD_FAILURE() << "expected a refusal";
  } catch (const Error& e) {
    for (const char* s : must_name) EXPECT_NE(std::string(e.what()).find(s), std::string::npos) << e.what();
  }
}

TEST(VsaMpcBankEntity, AWrongSizeIsRefusedWhenPlugged) {
  BankLoop loop;
  Graph& g = loop.g;
  g.create("VsaActuatorArray", "three").set_parameter("models", Value(std::string("AwAS AwAS AwAS")));
  expect_refusal([&] { g.plug("three.x", "bank.x"); }, {"bank.x", "three.x", "vector[20]", "vector[12]"});
  expect_refusal([&] { g.plug("three.tau", "bank.tau_ref"); }, {"bank.tau_ref", "vector[5]", "vector[3]"});
  expect_refusal([&] { g.plug("bank.motor_accel", "three.motor_accel"); }, {"three.motor_accel", "vector[10]"});
  expect_refusal([&] { g.set_constant(g.signal("bank.K_ref"), Value(VectorXd(VectorXd::Zero(2)))); }, {"bank.K_ref"});
  expect_refusal([&] { g.entity("bank").set_parameter("models", Value(std::string("AwAS AwAS"))); }, {"5 joints"});
  expect_refusal([&] { g.entity("bank").set_parameter("models", Value(std::string("AwAS Awas AwAS AwAS AwAS"))); },
                 {"Awas"});
  expect_refusal([&] { g.entity("bank").set_parameter("horizon", Value(std::int64_t{0})); }, {"horizon"});
  expect_refusal([&] { g.entity("bank").call("model_parameter", {Value(std::int64_t{5}), Value(std::string("k")),
                                                                 Value(1.0)}); }, {"no joint 5"});
  EXPECT_EQ(std::get<std::string>(g.entity("bank").get_parameter("models")), kModels) << "a refused setting is undone";
  g.run(10);
  EXPECT_FALSE(read<bool>(g, "bank.fault"));
}

TEST(VsaMpcBankEntity, ANonFiniteReferenceFaultsItsJointOnlyAndAWrongSizeEveryJoint) {
  BankLoop loop;
  Graph& g = loop.g;
  VectorXd tau = (VectorXd(kJoints) << 5.0, 2.0, NAN, -3.0, 1.0).finished();
  g.set_constant(g.signal("bank.tau_ref"), Value(tau));
  g.run(50);
  auto all_finite = [&] {
    for (const char* s : {"bank.motor_accel", "bank.tau_pred", "bank.K_pred", "bank.cost", "bank.iterations",
                          "bank.solve_us"})
      if (!read<VectorXd>(g, s).allFinite()) return false;
    return true;
  };
  EXPECT_EQ(read<VectorXd>(g, "bank.faults"), (VectorXd(kJoints) << 0, 0, 1, 0, 0).finished());
  EXPECT_TRUE(read<bool>(g, "bank.fault"));
  EXPECT_TRUE(read<bool>(g, "bank.fault_2"));
  EXPECT_FALSE(read<bool>(g, "bank.fault_1"));
  EXPECT_TRUE(all_finite());
  EXPECT_FALSE(read<bool>(g, "vsa.fault")) << "the array got finite commands";
  const auto diagnosis = [&] { return std::get<std::string>(*g.entity("bank").call("diagnosis", {})); };
  EXPECT_NE(diagnosis().find("joint 2: a non-finite input"), std::string::npos) << diagnosis();
  EXPECT_EQ(diagnosis().find("joint 1"), std::string::npos) << diagnosis();  // only the faulted joint
  tau[2] = 4.0;  // a good reference again: the joint recovers
  g.set_constant(g.signal("bank.tau_ref"), Value(tau));
  g.run(5);
  EXPECT_FALSE(read<bool>(g, "bank.fault"));
  EXPECT_EQ(diagnosis(), "ok");

  // A source of unfixed size (Gain with a scalar k) passes the plug check; its 3 elements
  // then reach a 5-joint bank at run time: every joint holds a safe command.
  auto& wave3 = g.create("Sine", "wave3");
  wave3.set_parameter("size", Value(std::int64_t{3}));
  g.create("Gain", "short_ref");
  g.plug("wave3.out", "short_ref.u");
  g.plug("short_ref.out", "bank.tau_ref");
  g.run(5);
  EXPECT_EQ(read<VectorXd>(g, "bank.faults"), VectorXd::Ones(kJoints));
  EXPECT_TRUE(all_finite());
  // ... and the diagnosis names the input and both sizes (it said "a non-finite input").
  EXPECT_NE(diagnosis().find("input bank.tau_ref got a vector[3] from short_ref.out but needs a vector[5]"),
            std::string::npos)
      << diagnosis();
}

// A stiffness reference a joint's actuator cannot reach is refused when set, naming the
// joint, its model, the value and the range (-100, 0 and 1e12 were accepted; the joint's
// torque went to 0); the old references stay.
TEST(VsaMpcBankEntity, UnreachableStiffnessReferencesAreRefusedNamingEachJoint) {
  BankLoop loop;
  Graph& g = loop.g;
  const VectorXd bad = (VectorXd(kJoints) << -100, NAN, 1e12, 0, 300).finished();
  try {
    g.set_constant(g.signal("bank.K_ref"), Value(bad));
    FAIL() << "accepted";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("cannot set bank.K_ref: joint 0 (AwAS) asks -100 N m/rad, outside its range ["),
              std::string::npos) << m;
    EXPECT_NE(m.find("joint 2 (AwAS) asks 1e+12 N m/rad"), std::string::npos) << m;
    EXPECT_NE(m.find("joint 3 (AwAS) asks 0 N m/rad"), std::string::npos) << m;
    EXPECT_EQ(m.find("joint 1"), std::string::npos) << "NaN is a free stiffness: " << m;
    EXPECT_EQ(m.find("joint 4"), std::string::npos) << "300 N m/rad is in MACCEPA's range: " << m;
  }
  const VectorXd kept = read<VectorXd>(g, "bank.K_ref");
  EXPECT_EQ(kept[2], kStiffnessRef[2]) << "the refused references are not taken";
}

TEST(VsaMpcBankEntity, UnpluggingTheStackedCommandsReturnsTheArrayToItsPerJointInputs) {
  // The stacked input's default (empty: not given) comes back on unplug, so the array
  // runs on and reads the per-joint motor_accel_<i> again.
  BankLoop loop;
  Graph& g = loop.g;
  g.run(20);
  g.unplug(g.signal("vsa.motor_accel"));
  g.set_constant(g.signal("vsa.motor_accel_1"), Value(VectorXd(VectorXd::Constant(2, 100.0))));
  // theta1' = x1' + q' (x1' the spring state's third entry, q' the link rate).
  const auto theta1_rates = [&] {
    const VectorXd x = read<VectorXd>(g, "vsa.x");
    const VectorXd v = read<VectorXd>(g, "v.out");
    return Eigen::Vector2d(x[2] + v[0], x[4 + 2] + v[1]);
  };
  const Eigen::Vector2d before = theta1_rates();
  g.run(10);  // no "neither plugged nor set" error
  const Eigen::Vector2d after = theta1_rates();
  // Joint 1's motor 1 at 100 rad/s^2 for 10 ticks of 0.1 ms: +0.1 rad/s. Joint 0 got its
  // per-joint default, 0: its motor kept its rate.
  EXPECT_NEAR(after[1] - before[1], 0.1, 1e-9);
  EXPECT_NEAR(after[0] - before[0], 0.0, 1e-9);
}

TEST(VsaMpcBankEntity, ASteadyTickAllocatesNothing) {
  BankLoop loop;
  Graph& g = loop.g;
  // With the torque-offset observer on its measured torques too.
  g.find("bank")->set_parameter("observer_rate", Value(1000.0));
  g.plug("vsa.tau", "bank.tau");
  for (const char* s : {"bank.tau_pred", "bank.K_pred", "bank.iterations", "bank.cost", "bank.solve_us", "bank.faults",
                        "bank.fault", "bank.iterations_3", "bank.fault_3", "bank.group_passes", "vsa.tau"})
    g.add_sink(g.signal(s));
  g.run(200);  // warm-up: first computations size the outputs
  EXPECT_EQ(sotvsa::test::allocations_during([&] { for (int i = 0; i < 200; ++i) g.step(); }), 0);
}

// The bounded tick from the graph: max_passes caps each lane group's backward passes per
// tick (group_passes sums them over the groups), on the bank and on a VsaMpc alike; a
// value out of range is refused, naming the parameter, and the old value stays.
TEST(VsaMpcBankEntity, MaxPassesCapsTheBanksPassesPerTickAndRefusesABadValue) {
  struct Worst {
    double group_passes = 0, iterations = 0;
    int groups = 0;
  };
  const auto worst_of = [](int cap) {
    BankLoop loop;
    Graph& g = loop.g;
    if (cap > 0) g.find("bank")->set_parameter("max_passes", Value(std::int64_t{cap}));
    g.add_sink(g.signal("bank.group_passes"));
    g.add_sink(g.signal("bank.iterations"));
    Worst w;
    bool faulted = false;
    for (int i = 0; i < 1500; ++i) {
      g.step();
      const Tick t = g.now() - 1;
      w.group_passes = std::max(w.group_passes, std::get<VectorXd>(g.signal("bank.group_passes").value_at(t))[0]);
      w.iterations = std::max(w.iterations, std::get<VectorXd>(g.signal("bank.iterations").value_at(t)).maxCoeff());
      faulted = faulted || std::get<bool>(g.signal("bank.fault").value_at(t));
    }
    // "5 joints: 2 lane groups (avx2+fma), 0 scalar", or with SOTVSA_SIMD=baseline
    // "... 0 lane groups (scalar), 5 scalar": the cap holds on both.
    const std::string layout = std::get<std::string>(*g.find("bank")->call("layout", {}));
    w.groups = std::stoi(layout.substr(layout.find(": ") + 2));
    EXPECT_FALSE(faulted) << "cap " << cap;
    return w;
  };
  const Worst free = worst_of(0), capped = worst_of(1);
  std::printf("    at most per tick: %.0f group passes and %.0f iterations of a joint uncapped, %.0f and %.0f with "
              "max_passes = 1 (%d lane groups)\n", free.group_passes, free.iterations, capped.group_passes,
              capped.iterations, capped.groups);
  EXPECT_GT(free.iterations, 1);  // a joint's iterations take a pass each at least
  EXPECT_LE(capped.iterations, 1);
  EXPECT_GE(free.group_passes, free.groups);
  if (free.groups > 0) {
    EXPECT_GT(free.group_passes, free.groups);
  }
  EXPECT_LE(capped.group_passes, capped.groups * 1);

  BankLoop loop;
  Entity& bank = *loop.g.find("bank");
  for (const std::int64_t bad : {std::int64_t{-1}, std::int64_t{2000000}}) {
    try {
      bank.set_parameter("max_passes", Value(bad));
      ADD_FAILURE() << "max_passes = " << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("max_passes must be in [0, 1000000] (0: no cap), got " + std::to_string(bad)),
                std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("(at bank.max_passes)"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(std::get<std::int64_t>(bank.get_parameter("max_passes")), 0);
  PluginLoader::instance().load("vsa");
  Entity& mpc = loop.g.create("VsaMpc", "knee");
  mpc.set_parameter("max_passes", Value(std::int64_t{4}));
  EXPECT_EQ(std::get<std::int64_t>(mpc.get_parameter("max_passes")), 4);
  EXPECT_THROW(mpc.set_parameter("max_passes", Value(std::int64_t{-3})), Error);
}

}  // namespace
}  // namespace sotvsa::vsa
