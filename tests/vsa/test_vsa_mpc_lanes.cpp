// VsaMpcLanes against the scalar VsaMpc: each lane must be the scalar MPC of its joint.
//
// The reference is independent of the code under test: one scalar VsaMpc per joint,
// each closing the loop with its own plant; the lanes get exactly the inputs the scalar
// MPCs got, tick by tick, and must give the same commands. The baseline kernel does the
// scalar code's arithmetic in the same order, so it must agree to rounding; the AVX2
// kernel fuses multiply-adds, so its rounding differs and a stopping test at its
// threshold can flip, which moves a command by at most what the solver's own tolerance
// allows (step_tolerance of the acceleration limit).
#include "vsa/math/actuator_plant.hpp"
#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/sea_model.hpp"
#include "vsa/math/vsa_mpc_bank.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

using namespace sotvsa::vsa;

namespace {

struct Comparison {
  double max_control_error = 0.0;  // max over ticks, lanes, both of control and motor_accel,
                                   // of |lane - scalar| / accel limit
  double max_torque_error = 0.0;   // of the predicted torque and stiffness [N m, N m/rad]
  double max_cost_error = 0.0;     // relative
  int lane_ticks = 0;
  // Lane-ticks where a discrete outcome differs: iterations, line-search trials, status,
  // from_shifted, fault, reason, consecutive faults, bounds_relaxed, regularisation > 0.
  int discrete_mismatches = 0;
  int iteration_mismatches = 0;
  int faults = 0;
  int lane_iterations = 0;
  // How often the rare paths ran (in the scalar reference), so that a test can show it
  // covered them: a regularised backward pass, a backtracked line search, a relaxed
  // bound, a first step from the shifted plan that was refused, the iteration cap.
  int regularised = 0, backtracked = 0, relaxed = 0, shifted_refused = 0, capped = 0;
  bool shifted_at_weights_tick = false;  // lane 0's scalar MPC took the shifted step then
  double max_control_ratio = 0.0;        // max |lane control| / its acceleration limit
  double max_estimate_error = 0.0;       // of the torque-offset estimates [N m]
};

// The inputs of one comparison run: a pulse train per lane (different amplitudes and
// phases) and the options that drive the rare paths.
struct Scenario {
  int ticks = 1000;
  double amplitude = 10.0;
  bool stiffness_on_lane1 = false;  // lane 1 tracks a stiffness reference
  int nan_lane = 2, nan_tick = -1;  // a NaN torque reference on one lane at one tick
  bool lane3_starts_at_limits = false;
  bool ramp_on_lane3 = false;       // lane 3 follows a previewed ramp (torque_ref_rate)
  int reset_tick = -1;              // VsaMpcLanes::reset() and the scalar MPCs' reset()
  int stiffness_weights_tick = -1;  // lane 0 gets stiffness weights at this tick
  int max_iterations = 50, horizon = 25;
  int max_passes = 0;      // the bounded tick's cap (0: none)
  bool linearise_at_shifted_trajectory = true;
  bool x1_rate_weight_on_lane2 = false;  // a weight the defaults leave at 0
  double stiffness_weight_scale = 1.0;   // of lane 0's weights at stiffness_weights_tick
  bool terminal_stiffness_only = false;  // ... the running one left at 0
  // The torque-offset observer on every lane at this rate, with a different offset at the
  // actuator's output of each lane from tick 300 (0: observer off, no offset).
  double observer_rate = 0.0;
  std::function<void(int tick)> before_tick = {};  // e.g. a model parameter changed mid-run
};

void account(Comparison& c, const VsaMpcOutput& s, const VsaMpcOutput& v, const ActuatorLimits& l, int tick) {
  const Eigen::Vector2d scale(l.x1_accel_max, l.x2_accel_max);
  c.max_control_error = std::max({c.max_control_error,
                                  (s.control - v.control).cwiseQuotient(scale).lpNorm<Eigen::Infinity>(),
                                  (s.motor_accel - v.motor_accel).cwiseQuotient(scale).lpNorm<Eigen::Infinity>()});
  c.max_control_ratio = std::max(c.max_control_ratio, v.control.cwiseQuotient(scale).lpNorm<Eigen::Infinity>());
  c.max_estimate_error = std::max(c.max_estimate_error, std::abs(s.disturbance_estimate - v.disturbance_estimate));
  c.max_torque_error = std::max({c.max_torque_error, std::abs(s.predicted_torque - v.predicted_torque),
                                 std::abs(s.predicted_stiffness - v.predicted_stiffness)});
  if (!s.fault && !v.fault) {
    c.max_cost_error = std::max(c.max_cost_error, std::abs(s.stats.cost - v.stats.cost) / std::max(1e-12, std::abs(s.stats.cost)));
  }
  const bool same = s.stats.iterations == v.stats.iterations &&
                    s.stats.line_search_trials == v.stats.line_search_trials && s.stats.status == v.stats.status &&
                    s.stats.from_shifted == v.stats.from_shifted && s.fault == v.fault && s.reason == v.reason &&
                    s.consecutive_faults == v.consecutive_faults && s.bounds_relaxed == v.bounds_relaxed &&
                    (s.stats.regularisation > 0) == (v.stats.regularisation > 0);
  c.discrete_mismatches += !same;
  c.iteration_mismatches += s.stats.iterations != v.stats.iterations;
  c.faults += v.fault;
  c.lane_iterations += v.stats.iterations;
  c.regularised += s.stats.regularisation > 0.0;
  c.backtracked += s.stats.line_search_trials > s.stats.iterations;
  c.relaxed += s.bounds_relaxed;
  c.shifted_refused += tick > 0 && !s.stats.from_shifted;
  c.capped += s.stats.status == DdpStatus::kIterationCap;
  ++c.lane_ticks;
}

// One scalar VsaMpc per joint closes the loop with its plant; the lanes get exactly the
// inputs the scalar MPCs got, tick by tick.
Comparison compare(const std::vector<const ActuatorModel*>& models, LaneInstructionSet isa, const Scenario& sc) {
  const int n = static_cast<int>(models.size());
  std::vector<VsaMpcSettings> settings(n);
  std::vector<std::unique_ptr<VsaMpc>> scalar;
  std::vector<std::unique_ptr<ActuatorPlant>> plants;
  for (int j = 0; j < n; ++j) {
    settings[j].weights = default_weights(*models[j]);
    settings[j].max_iterations = sc.max_iterations;
    settings[j].max_passes = sc.max_passes;
    settings[j].horizon = sc.horizon;
    settings[j].linearise_at_shifted_trajectory = sc.linearise_at_shifted_trajectory;
    settings[j].disturbance_observer_rate = sc.observer_rate;
    if (sc.x1_rate_weight_on_lane2 && j == 2) {
      const ActuatorLimits& l = models[j]->limits();
      settings[j].weights.velocity[0] = 1e-3 / (l.x1_rate_max * l.x1_rate_max);
    }
    scalar.push_back(std::make_unique<VsaMpc>(*models[j], settings[j]));
    plants.push_back(std::make_unique<ActuatorPlant>(*models[j], settings[j].dt));
    const ActuatorLimits& l = models[j]->limits();
    const double x2 = std::isfinite(l.x2_min + l.x2_max) ? 0.5 * (l.x2_min + l.x2_max) : 0.0;
    plants[j]->reset(0.0, x2);
    // At both position limits: every bound of the first solves must be relaxed.
    if (sc.lane3_starts_at_limits && j == 3) plants[j]->reset(l.x1_max, l.x2_min);
  }
  VsaMpcLanes lanes(models, settings, isa);
  std::vector<VsaMpcInput> inputs(n);
  Comparison c;
  for (int tick = 0; tick < sc.ticks; ++tick) {
    if (sc.before_tick) sc.before_tick(tick);
    if (tick == sc.reset_tick) {
      lanes.reset();
      for (auto& m : scalar) m->reset();
    }
    if (tick == sc.stiffness_weights_tick) {
      const double k0 = models[0]->stiffness(0.0, plants[0]->output().spring_state[1]);
      const double running = sc.terminal_stiffness_only ? 0.0 : sc.stiffness_weight_scale * 10.0 / (k0 * k0);
      const double terminal = sc.stiffness_weight_scale * 100.0 / (k0 * k0);
      lanes.set_stiffness_weights(0, running, terminal);
      scalar[0]->set_stiffness_weights(running, terminal);
    }
    for (int j = 0; j < n; ++j) {
      const PlantOutput& y = plants[j]->output();
      VsaMpcInput& in = inputs[j];
      in.state = y.spring_state;
      in.link_rate = y.q_rate;
      in.link_accel = y.q_accel;
      in.measured_torque = y.torque;
      // 10 ms pulses, lane-dependent sign, size and phase: steps every few ms somewhere.
      const int phase = (tick + 37 * j) % 200;
      in.torque_ref = (phase < 100 ? 1.0 : -0.3) * sc.amplitude * (1.0 - 0.15 * j);
      in.torque_ref_rate = 0.0;
      if (sc.ramp_on_lane3 && j == 3) {
        // A triangle wave at 2000 N m/s, its slope previewed, as a first-order hold does.
        const double t = (tick % 100) * 1e-4;
        in.torque_ref_rate = (tick / 100) % 2 == 0 ? 2000.0 : -2000.0;
        in.torque_ref = in.torque_ref_rate > 0 ? -5.0 + 2000.0 * t : 15.0 - 2000.0 * t;
      }
      const bool stiffness = sc.stiffness_on_lane1 ? j == 1 : (sc.stiffness_weights_tick >= 0 && j == 0);
      in.stiffness_ref = stiffness ? 1.2 * models[j]->stiffness(0.0, y.spring_state[1]) : NAN;
      // previewed as a ramp of +-5000 N m/rad/s (the knots' K*_t: the lanes' k_step as the scalar's)
      in.stiffness_ref_rate = stiffness ? ((tick / 100) % 2 == 0 ? 5e3 : -5e3) : 0.0;
      if (j == sc.nan_lane && tick == sc.nan_tick) in.torque_ref = NAN;
    }
    lanes.step(inputs);
    for (int j = 0; j < n; ++j) {
      const VsaMpcOutput& s = scalar[j]->step(inputs[j]);
      const VsaMpcOutput& v = lanes.output(j);
      account(c, s, v, models[j]->limits(), tick);
      if (j == 0 && tick == sc.stiffness_weights_tick) c.shifted_at_weights_tick = s.stats.from_shifted;
      EXPECT_TRUE(v.control.allFinite() && v.motor_accel.allFinite());
      const double offset = sc.observer_rate > 0.0 && tick >= 300 ? 2.0 - 1.5 * j : 0.0;
      plants[j]->step(s.motor_accel, 0.0, offset);
    }
  }
  std::printf("    %s, %d lanes, %d ticks: max |du|/limit %.2e, max predicted-torque error %.2e, cost %.1e; "
              "%d discrete mismatches (%d in iterations), %.2f iterations per lane-tick; lane-ticks "
              "regularised %d, backtracked %d, relaxed %d, shifted refused %d, capped %d\n",
              lanes.instruction_set(), n, sc.ticks, c.max_control_error, c.max_torque_error, c.max_cost_error,
              c.discrete_mismatches, c.iteration_mismatches, static_cast<double>(c.lane_iterations) / c.lane_ticks,
              c.regularised, c.backtracked, c.relaxed, c.shifted_refused, c.capped);
  return c;
}

// The baseline kernel runs the scalar solver's own templates (the problem, both backward
// passes), so without fused multiply-adds (the default build) it does the scalar code's
// arithmetic exactly: every command, prediction and cost bit for bit, Levenberg-Marquardt
// steps included. A build that may contract (-march=native: FMA) can fuse the scalar
// and the lane code differently, so there the values agree to rounding (amplified by
// Quu's conditioning after a regularised step) and every discrete outcome exactly.
void expect_scalar_to_rounding(const Comparison& c) {
  EXPECT_EQ(c.discrete_mismatches, 0);
#if defined(__FMA__)
  EXPECT_LT(c.max_control_error, 1e-9);
  EXPECT_LT(c.max_torque_error, 1e-9);
  EXPECT_LT(c.max_cost_error, 1e-10);
#else
  EXPECT_EQ(c.max_control_error, 0.0);
  EXPECT_EQ(c.max_torque_error, 0.0);
  EXPECT_EQ(c.max_cost_error, 0.0);
#endif
}

// Pulses on every lane, a stiffness reference on lane 1, a previewed ramp on lane 3.
Scenario mixed_scenario() {
  return Scenario{.ticks = 2000, .stiffness_on_lane1 = true, .ramp_on_lane3 = true};
}

// Each model's default settings (default_weights).
std::vector<VsaMpcSettings> default_settings_for(const std::vector<const ActuatorModel*>& models) {
  std::vector<VsaMpcSettings> settings(models.size());
  for (std::size_t j = 0; j < models.size(); ++j) settings[j].weights = default_weights(*models[j]);
  return settings;
}

struct Models {
  AwasModel awas[4];
  MaccepaModel maccepa[4];
  SeaModel sea[3];
  Models() {
    // Different parameters per lane: the kernel must not assume one model.
    awas[1].set_parameter("k", 8e4);
    awas[2].set_parameter("k", 1.2e5);
    maccepa[1].set_parameter("k", 2.5e4);
    maccepa[3].set_parameter("B", 0.07);
    sea[1].set_parameter("k", 400.0);
  }
  std::vector<const ActuatorModel*> awas_lanes() const { return {&awas[0], &awas[1], &awas[2], &awas[3]}; }
  std::vector<const ActuatorModel*> maccepa_lanes() const {
    return {&maccepa[0], &maccepa[1], &maccepa[2], &maccepa[3]};
  }
};

}  // namespace

TEST(VsaMpcLanes, BaselineKernelEqualsTheScalarMpcToRounding) {
  Models m;
  const Scenario sc = mixed_scenario();
  for (const auto& lanes : {m.awas_lanes(), m.maccepa_lanes()}) {
    const Comparison c = compare(lanes, LaneInstructionSet::kBaseline, sc);
    expect_scalar_to_rounding(c);
    EXPECT_GT(c.regularised, 0);
    EXPECT_GT(c.backtracked, 0);
  }
}

TEST(VsaMpcLanes, BestKernelAgreesWithTheScalarMpc) {
  // The AVX2 kernel fuses multiply-adds, so its rounding differs and a stopping test at
  // its threshold can flip now and then; the commands stay within 1e-6 of the limits
  // (measured: 1e-13 to 3e-8).
  Models m;
  const Scenario sc = mixed_scenario();
  for (const auto& lanes : {m.awas_lanes(), m.maccepa_lanes()}) {
    const Comparison c = compare(lanes, LaneInstructionSet::kBest, sc);
    EXPECT_LT(c.max_control_error, 1e-6);
    EXPECT_LE(c.discrete_mismatches, c.lane_ticks / 1000);
  }
}

TEST(VsaMpcLanes, AModelWithoutAVectorLawGoesThroughItsOwnEvaluate) {
  Models m;
  const Scenario sc{.amplitude = 5.0};
  expect_scalar_to_rounding(compare({&m.sea[0], &m.sea[1], &m.sea[2]}, LaneInstructionSet::kBaseline, sc));
}

TEST(VsaMpcLanes, ANonFiniteInputFaultsOnlyItsLane) {
  Models m;
  // Lane 2 gets a NaN reference at tick 300: it faults there, as its scalar twin does,
  // and the other lanes' commands stay the scalar ones.
  const Scenario sc{.ticks = 600, .nan_tick = 300};
  const Comparison c = compare(m.awas_lanes(), LaneInstructionSet::kBaseline, sc);
  EXPECT_EQ(c.faults, 1);
  expect_scalar_to_rounding(c);
}

TEST(VsaMpcLanes, ANonFiniteInputOnTheFirstLaneAtTheFirstTick) {
  // The start-up case (no valid sensor yet) on lane 0, for a vector law and for a model
  // evaluated through its callback (whose lanes must all hold a model from the start).
  Models m;
  const Scenario sc{.ticks = 300, .nan_lane = 0, .nan_tick = 0};
  for (const auto& lanes : {m.awas_lanes(), std::vector<const ActuatorModel*>{&m.sea[0], &m.sea[1], &m.sea[2]}}) {
    const Comparison c = compare(lanes, LaneInstructionSet::kBaseline, sc);
    EXPECT_EQ(c.faults, 1);
    expect_scalar_to_rounding(c);
  }
}

TEST(VsaMpcLanes, ATooHardReferenceHitsTheLimitsAsTheScalarMpcDoes) {
  // 40 N m pulses saturate the motors and drive plans onto the barriers, through the
  // line search's backtracking and Levenberg-Marquardt; lane 3 starts at its position
  // limits, so its first solves need relaxed bounds.
  Models m;
  const Scenario sc{.ticks = 1500, .amplitude = 40.0, .lane3_starts_at_limits = true};
  const Comparison c = compare(m.maccepa_lanes(), LaneInstructionSet::kBaseline, sc);
  expect_scalar_to_rounding(c);
  // The paths this test is for did run.
  EXPECT_GT(c.regularised, 0);
  EXPECT_GT(c.backtracked, 0);
  EXPECT_GT(c.relaxed, 0);
  EXPECT_GT(c.shifted_refused, 0);
}

TEST(VsaMpcLanes, ResetStiffnessWeightsIterationCapAndOtherSettingsAsTheScalarMpc) {
  Models m;
  Scenario sc;
  sc.ticks = 800;
  sc.reset_tick = 400;
  sc.stiffness_weights_tick = 200;
  sc.max_iterations = 3;  // the cap is reached at every pulse edge
  sc.horizon = 20;
  const Comparison capped = compare(m.awas_lanes(), LaneInstructionSet::kBaseline, sc);
  expect_scalar_to_rounding(capped);
  EXPECT_GT(capped.capped, 0);
  sc.max_iterations = 50;
  sc.linearise_at_shifted_trajectory = false;
  sc.x1_rate_weight_on_lane2 = true;
  expect_scalar_to_rounding(compare(m.maccepa_lanes(), LaneInstructionSet::kBaseline, sc));
}

TEST(VsaMpcLanes, TheTorqueOffsetObserverAsTheScalarMpc) {
  // Per-lane offsets at the output from tick 300, each lane's observer in its VsaMpc's
  // prepare(): the estimates are the scalar MPCs' bit for bit, and the solves as always.
  Models m;
  const Scenario sc{.ticks = 1000, .observer_rate = 1000.0};
  for (const auto& models : {m.awas_lanes(), m.maccepa_lanes()}) {
    const Comparison c = compare(models, LaneInstructionSet::kBaseline, sc);
    expect_scalar_to_rounding(c);
    EXPECT_EQ(c.max_estimate_error, 0.0);
  }
}

TEST(VsaMpcLanes, TheShortestAndLongestHorizonsAsTheScalarMpc) {
  // The knots' window slides one knot per tick and is copied back every 32 ticks: at
  // horizon 32 (the storage's whole window) and 1 (no knot but the last), over enough
  // ticks for many slides and copies, with a NaN tick on lane 1 so that partial groups
  // take the per-lane shift in between.
  Models m;
  for (int horizon : {1, 32}) {
    const Scenario sc{.ticks = 300, .nan_lane = 1, .nan_tick = 130, .horizon = horizon};
    const Comparison c = compare(m.awas_lanes(), LaneInstructionSet::kBaseline, sc);
    SCOPED_TRACE(horizon);
    expect_scalar_to_rounding(c);
    EXPECT_GT(c.faults, 0);  // the NaN tick
  }
}

TEST(VsaMpcLanes, AStiffnessWeightSwitchedOnMidRunAsTheScalarMpc) {
  // From free stiffness, where no lane needs the stiffness's gradient and the kernel does
  // not compute it, to modest stiffness weights on lane 0 (running and terminal, or
  // terminal only): the warm start's first step at the switch uses the knots' gradients,
  // which must be there, as in the scalar solver's knots.
  Models m;
  for (bool terminal_only : {false, true}) {
    const Scenario sc{.ticks = 400, .stiffness_weights_tick = 150, .stiffness_weight_scale = 1e-3,
                      .terminal_stiffness_only = terminal_only};
    SCOPED_TRACE(terminal_only ? "terminal weight only" : "running and terminal weights");
    const Comparison c = compare(m.awas_lanes(), LaneInstructionSet::kBaseline, sc);
    expect_scalar_to_rounding(c);
    EXPECT_TRUE(c.shifted_at_weights_tick) << "the scalar MPC refused the shifted step at the switch: nothing tested";
  }
}

TEST(VsaMpcLanes, AModelLimitChangedBetweenTicksAsTheScalarMpc) {
  // The lanes read the models' limits every tick; so must the scalar MPC, whose step
  // tolerance is relative to the acceleration limits.
  Models m;
  Scenario sc;
  sc.ticks = 600;
  sc.before_tick = [&](int tick) {
    if (tick != 300) return;
    for (AwasModel& model : m.awas) {
      model.set_parameter("x1_accel_max", 500.0);
      model.set_parameter("x2_accel_max", 5.0);
    }
  };
  const Comparison c = compare(m.awas_lanes(), LaneInstructionSet::kBaseline, sc);
  expect_scalar_to_rounding(c);
  EXPECT_LE(c.max_control_ratio, 1.0);  // within the limits in force, before and after
}

TEST(VsaMpcLanes, GroupWorkIsNoneAfterATickThatSolvedNoLaneAndBadLanesAreRefused) {
  Models m;
  const std::vector<const ActuatorModel*> models = m.awas_lanes();
  const std::vector<VsaMpcSettings> settings = default_settings_for(models);
  VsaMpcLanes lanes(models, settings, LaneInstructionSet::kBaseline);
  std::vector<VsaMpcInput> in(4);
  for (auto& i : in) i.torque_ref = 5.0;
  lanes.step(in);
  EXPECT_GT(lanes.group_work().backward_passes, 0);
  for (auto& i : in) i.torque_ref = NAN;
  lanes.step(in);
  EXPECT_EQ(lanes.group_work().backward_passes, 0);
  EXPECT_EQ(lanes.group_work().rollouts, 0);
  EXPECT_THROW(lanes.seed(4, {}), std::out_of_range);
  EXPECT_THROW(lanes.set_stiffness_weights(-1, 0.0, 0.0), std::out_of_range);
}

TEST(VsaMpcLanes, ALanesResultDoesNotDependOnTheOtherLanes) {
  // Lane 0 gets the same inputs in two groups whose other lanes differ (gentle pulses,
  // then 40 N m pulses that need regularisation and backtracking): its outputs must be
  // bitwise the same.
  Models m;
  const std::vector<const ActuatorModel*> models = m.awas_lanes();
  const std::vector<VsaMpcSettings> settings = default_settings_for(models);
  VsaMpcLanes gentle(models, settings, LaneInstructionSet::kBaseline);
  VsaMpcLanes hard(models, settings, LaneInstructionSet::kBaseline);
  ActuatorPlant plant(*models[0], 1e-4);
  plant.reset(0.0, 0.06);
  std::vector<ActuatorPlant> others(3, ActuatorPlant(*models[1], 1e-4));
  for (auto& p : others) p.reset(0.0, 0.06);
  std::vector<VsaMpcInput> a(4), b(4);
  int differing = 0, regularised = 0;
  for (int tick = 0; tick < 1000; ++tick) {
    VsaMpcInput in;
    in.state = plant.output().spring_state;
    in.link_rate = plant.output().q_rate;
    in.link_accel = plant.output().q_accel;
    in.torque_ref = (tick % 200) < 100 ? 8.0 : -3.0;
    a[0] = b[0] = in;
    for (int j = 1; j < 4; ++j) {
      const PlantOutput& y = others[j - 1].output();
      a[j].state = b[j].state = y.spring_state;
      a[j].link_rate = b[j].link_rate = y.q_rate;
      a[j].torque_ref = 1.0;
      b[j].torque_ref = ((tick + 31 * j) % 150) < 75 ? 40.0 : -40.0;
    }
    gentle.step(a);
    hard.step(b);
    const VsaMpcOutput& x = gentle.output(0);
    const VsaMpcOutput& y = hard.output(0);
    differing += !(x.control == y.control && x.stats.iterations == y.stats.iterations && x.stats.cost == y.stats.cost);
    for (int j = 1; j < 4; ++j) regularised += hard.output(j).stats.regularisation > 0;
    plant.step(x.motor_accel, 0.0);
    for (int j = 1; j < 4; ++j) others[j - 1].step(hard.output(j).motor_accel, 0.0);
  }
  EXPECT_EQ(differing, 0);
  EXPECT_GT(regularised, 0) << "the other lanes did not need regularisation: the test shows nothing";
}

TEST(VsaMpcLanes, ASeededPlanStartsTheNextSolveAsInTheScalarMpc) {
  // Each lane's plan solved for tau* = 6 + l N m seeds the lanes and scalar MPCs that
  // have run warm ticks elsewhere; their next tick, for 6.5 + l N m, must start from the
  // seed (not from the shifted warm plan, not from zeros) and agree to rounding.
  Models m;
  const std::vector<const ActuatorModel*> models = m.awas_lanes();
  const std::vector<VsaMpcSettings> settings = default_settings_for(models);
  VsaMpcLanes lanes(models, settings, LaneInstructionSet::kBaseline);
  std::vector<std::unique_ptr<VsaMpc>> scalar;
  std::vector<VsaMpcInput> in(4);
  std::vector<std::vector<Eigen::Vector2d>> plans(4);
  for (int l = 0; l < 4; ++l) {
    scalar.push_back(std::make_unique<VsaMpc>(*models[l], settings[l]));
    in[l].state = Eigen::Vector4d(0.0, 0.06, 0.0, 0.0);
    in[l].torque_ref = 6.0 + l;
    VsaMpc source(*models[l], settings[l]);
    source.step(in[l]);
    for (int t = 0; t < settings[l].horizon; ++t) plans[l].push_back(source.solver().control(t));
  }
  // Warm starts to be forgotten: a few ticks at another reference.
  std::vector<VsaMpcInput> other = in;
  for (auto& o : other) o.torque_ref = -2.0;
  for (int tick = 0; tick < 3; ++tick) {
    lanes.step(other);
    for (int l = 0; l < 4; ++l) scalar[l]->step(other[l]);
  }
  for (int l = 0; l < 4; ++l) {
    lanes.seed(l, plans[l]);
    scalar[l]->seed(plans[l]);
    in[l].torque_ref += 0.5;
  }
  lanes.step(in);
  for (int l = 0; l < 4; ++l) {
    const VsaMpcOutput& s = scalar[l]->step(in[l]);
    const VsaMpcOutput& v = lanes.output(l);
    EXPECT_FALSE(s.stats.from_shifted);
    EXPECT_FALSE(v.stats.from_shifted);
    EXPECT_EQ(v.stats.iterations, s.stats.iterations) << "lane " << l;
    EXPECT_NEAR(v.stats.initial_cost, s.stats.initial_cost, 1e-12 * s.stats.initial_cost);
    EXPECT_NEAR(v.control[0], s.control[0], 1e-9 * models[l]->limits().x1_accel_max);
    EXPECT_NEAR(v.control[1], s.control[1], 1e-9 * models[l]->limits().x2_accel_max);
    // The seed's rollout is the initial cost: below that of zero controls (the spring
    // stays at rest, 6.5 + l N m from the reference at every knot; most of that error is
    // unavoidable in 2.5 ms, so the seed saves 30-40 % of it), and the solve from the
    // seed needs fewer iterations.
    VsaMpc zero(*models[l], settings[l]);
    const DdpStatistics from_zero = zero.step(in[l]).stats;
    EXPECT_LT(s.stats.initial_cost, 0.8 * from_zero.initial_cost) << "lane " << l;
    EXPECT_LT(s.stats.iterations, from_zero.iterations) << "lane " << l;
  }
}

TEST(VsaMpcLanes, RefusesJointsThatCannotShareLanesWithAClearMessage) {
  Models m;
  std::vector<const ActuatorModel*> mixed = {&m.awas[0], &m.maccepa[0]};
  std::vector<VsaMpcSettings> settings(2);
  settings[0].weights = default_weights(m.awas[0]);
  settings[1].weights = default_weights(m.maccepa[0]);
  try {
    VsaMpcLanes lanes(mixed, settings);
    FAIL() << "mixed spring laws accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lane 1 (MACCEPA) cannot share lanes with lane 0 (AwAS)"), std::string::npos)
        << e.what();
  }
  std::vector<const ActuatorModel*> five(5, &m.awas[0]);
  std::vector<VsaMpcSettings> five_settings(5);
  EXPECT_THROW(VsaMpcLanes(five, five_settings), std::invalid_argument);
  std::vector<const ActuatorModel*> two = {&m.awas[0], &m.awas[1]};
  std::vector<VsaMpcSettings> horizons(2);
  horizons[1].horizon = 20;
  EXPECT_FALSE(VsaMpcLanes::can_share_lanes(m.awas[0], horizons[0], m.awas[1], horizons[1]));
  EXPECT_THROW(VsaMpcLanes(two, horizons), std::invalid_argument);
}

TEST(VsaMpcBank, GroupsJointsByLawAndEachJointIsItsScalarMpc) {
  // 11 joints in the robot's order, three laws and one full-Newton joint (which cannot
  // share lanes): 7 AwAS -> groups of 4 + 3, 2 MACCEPA -> 1 group, 1 SEA -> 1 group.
  Models m;
  std::vector<const ActuatorModel*> models = {&m.awas[0],    &m.maccepa[0], &m.awas[1], &m.sea[0],
                                              &m.awas[2],    &m.awas[3],    &m.maccepa[1], &m.awas[0],
                                              &m.awas[1],    &m.awas[2],    &m.maccepa[2]};
  const int n = static_cast<int>(models.size());
  std::vector<VsaMpcSettings> settings(n);
  for (int j = 0; j < n; ++j) settings[j].weights = default_weights(*models[j]);
  settings[10].weights.gauss_newton = false;
  // The torque-offset observer on some joints of each group (and on the scalar one).
  for (int j : {1, 2, 3, 5, 10}) settings[j].disturbance_observer_rate = 500.0 + 100.0 * j;
  VsaMpcBank bank(models, settings, LaneInstructionSet::kBaseline);
  EXPECT_EQ(bank.lane_groups(), 4);
  EXPECT_EQ(bank.scalar_joints(), 1);
  std::vector<std::unique_ptr<VsaMpc>> scalar;
  std::vector<std::unique_ptr<ActuatorPlant>> plants;
  for (int j = 0; j < n; ++j) {
    scalar.push_back(std::make_unique<VsaMpc>(*models[j], settings[j]));
    plants.push_back(std::make_unique<ActuatorPlant>(*models[j], 1e-4));
    const ActuatorLimits& l = models[j]->limits();
    plants[j]->reset(0.0, std::isfinite(l.x2_min + l.x2_max) ? 0.5 * (l.x2_min + l.x2_max) : 0.0);
  }
  std::vector<VsaMpcInput> inputs(n);
  double worst = 0.0;
  for (int tick = 0; tick < 600; ++tick) {
    for (int j = 0; j < n; ++j) {
      const PlantOutput& y = plants[j]->output();
      inputs[j].state = y.spring_state;
      inputs[j].link_rate = y.q_rate;
      inputs[j].link_accel = y.q_accel;
      inputs[j].measured_torque = y.torque;
      inputs[j].torque_ref = ((tick + 29 * j) % 200 < 100 ? 6.0 : -2.0) * (models[j] == &m.sea[0] ? 0.5 : 1.0);
    }
    bank.step(inputs);
    for (int j = 0; j < n; ++j) {
      const VsaMpcOutput& s = scalar[j]->step(inputs[j]);
      const ActuatorLimits& l = models[j]->limits();
      worst = std::max(worst, (s.control - bank.output(j).control).cwiseQuotient(
                                  Eigen::Vector2d(l.x1_accel_max, l.x2_accel_max)).lpNorm<Eigen::Infinity>());
      ASSERT_EQ(s.fault, bank.output(j).fault) << "joint " << j << " tick " << tick;
      ASSERT_EQ(s.disturbance_estimate, bank.output(j).disturbance_estimate) << "joint " << j << " tick " << tick;
      // An offset at every joint's output from tick 300, which only the observing joints see.
      plants[j]->step(s.motor_accel, 0.0, tick >= 300 ? 1.0 + 0.25 * j : 0.0);
    }
  }
  EXPECT_LT(worst, 1e-9);
}

// ---- The bounded tick: max_passes ----

// A lane group of one joint under the pass cap counts the passes its scalar MPC counts
// (one per backward pass, the retries with more regularisation and a refused shifted
// step included), so it stops where the scalar MPC stops: it is that MPC, capped.
TEST(VsaMpcLanes, AOneJointGroupUnderThePassCapIsTheScalarMpcUnderIt) {
  Models m;
  const Scenario sc{.ticks = 1500, .amplitude = 30.0, .max_passes = 2};  // several passes a step, cut at 2
  for (const ActuatorModel* model : {static_cast<const ActuatorModel*>(&m.awas[1]),
                                     static_cast<const ActuatorModel*>(&m.maccepa[1])}) {
    const Comparison c = compare({model}, LaneInstructionSet::kBaseline, sc);
#ifdef __FMA__
    // A -march=native build (SOTVSA_NATIVE: AVX-512 here) fuses multiply-adds in the
    // baseline copy too, differently from the scalar code: the AVX2 kernel's tolerance
    // (this scenario's steps, capped and backtracking at every edge, amplify rounding
    // to 9e-8 of the limits there).
    EXPECT_LT(c.max_control_error, 1e-6);
    EXPECT_LE(c.discrete_mismatches, c.lane_ticks / 1000);
#else
    expect_scalar_to_rounding(c);
#endif
    EXPECT_GT(c.capped, 0) << model->name() << ": the cap never bound, the test shows nothing";
    EXPECT_EQ(c.faults, 0);
    const Comparison best = compare({model}, LaneInstructionSet::kBest, sc);
    EXPECT_LT(best.max_control_error, 1e-6);
    EXPECT_LE(best.discrete_mismatches, best.lane_ticks / 1000);
  }
}

namespace {

// A bank of AwAS and MACCEPA joints (two lane groups and a partial one), each closing
// the loop with its own plant on pulses: what each tick commanded, and the passes.
struct BankRun {
  std::vector<double> commands;       // motor_accel of every joint, tick after tick
  int max_group_passes = 0;           // the most one group (or scalar joint) took in a tick
  int max_bank_passes = 0;            // the most VsaMpcBank::group_work took in a tick
  int capped = 0, faults = 0;         // joint-ticks stopped by a cap, faulted
  int groups = 0;
};

// How a tick's items are stepped: step() itself, its items in reverse order, or its
// odd items on a second thread while this one does the even ones (work_share.hpp).
enum class Stepping { whole, reversed, two_threads };

BankRun run_bank(LaneInstructionSet isa, int max_passes, int ticks = 1200, Stepping stepping = Stepping::whole) {
  static const AwasModel awas;
  static const MaccepaModel maccepa;
  std::vector<const ActuatorModel*> models;
  for (int j = 0; j < 11; ++j) models.push_back(j % 3 == 1 ? static_cast<const ActuatorModel*>(&maccepa) : &awas);
  const int n = static_cast<int>(models.size());
  std::vector<VsaMpcSettings> settings(n);
  std::vector<std::unique_ptr<ActuatorPlant>> plants;
  for (int j = 0; j < n; ++j) {
    settings[j].weights = default_weights(*models[j]);
    settings[j].max_passes = max_passes;
    plants.push_back(std::make_unique<ActuatorPlant>(*models[j], 1e-4));
    const ActuatorLimits& l = models[j]->limits();
    plants[j]->reset(0.0, 0.5 * (l.x2_min + l.x2_max));
  }
  VsaMpcBank bank(models, settings, isa);
  BankRun r;
  r.groups = bank.lane_groups();
  std::vector<VsaMpcInput> inputs(n);
  for (int tick = 0; tick < ticks; ++tick) {
    for (int j = 0; j < n; ++j) {
      const PlantOutput& y = plants[j]->output();
      inputs[j].state = y.spring_state;
      inputs[j].link_rate = y.q_rate;
      inputs[j].link_accel = y.q_accel;
      inputs[j].torque_ref = ((tick + 23 * j) % 300 < 150 ? 25.0 : -8.0) * (1.0 - 0.05 * j);
    }
    const int items = bank.work_items();
    switch (stepping) {
      case Stepping::whole: bank.step(inputs); break;
      case Stepping::reversed:
        for (int i = items - 1; i >= 0; --i) bank.step_item(i, inputs);
        break;
      case Stepping::two_threads: {
        std::thread odd([&] {
          for (int i = 1; i < items; i += 2) bank.step_item(i, inputs);
        });
        for (int i = 0; i < items; i += 2) bank.step_item(i, inputs);
        odd.join();
        break;
      }
    }
    r.max_bank_passes = std::max(r.max_bank_passes, bank.group_work().backward_passes);
    for (int j = 0; j < n; ++j) {
      const VsaMpcOutput& o = bank.output(j);
      r.max_group_passes = std::max(r.max_group_passes, o.stats.backward_passes);
      r.capped += o.stats.status == DdpStatus::kIterationCap;
      r.faults += o.fault;
      r.commands.push_back(o.motor_accel[0]);
      r.commands.push_back(o.motor_accel[1]);
      plants[j]->step(o.motor_accel, 0.0);
    }
  }
  return r;
}

const char* name_of(LaneInstructionSet isa) {
  return isa == LaneInstructionSet::kBest ? "best" : isa == LaneInstructionSet::kBaseline ? "baseline" : "scalar";
}

}  // namespace

// The bank's items are independent: in any order, on two threads at once, every command
// is the one step() gives, bit for bit (what lets a run share them with helper threads).
TEST(VsaMpcBank, ItsItemsGiveTheSameCommandsInAnyOrderAndOnTwoThreads) {
  for (LaneInstructionSet isa : {LaneInstructionSet::kBest, LaneInstructionSet::kBaseline, LaneInstructionSet::kScalar}) {
    const BankRun whole = run_bank(isa, 0, 600);
    ASSERT_GE(whole.groups + (isa == LaneInstructionSet::kScalar ? 11 : 0), 2) << name_of(isa);
    EXPECT_EQ(run_bank(isa, 0, 600, Stepping::reversed).commands, whole.commands) << name_of(isa);
    EXPECT_EQ(run_bank(isa, 0, 600, Stepping::two_threads).commands, whole.commands) << name_of(isa);
  }
}

TEST(VsaMpcBank, APassCapIsHonouredInEveryTickAndOnEveryPath) {
  for (const LaneInstructionSet isa : {LaneInstructionSet::kBest, LaneInstructionSet::kBaseline,
                                       LaneInstructionSet::kScalar}) {
    const BankRun free = run_bank(isa, 0);
    const BankRun capped = run_bank(isa, 2);
    std::printf("    %s: uncapped at most %d passes per group, %d per bank tick; capped at 2: %d, %d (%d "
                "joint-ticks capped)\n", name_of(isa), free.max_group_passes, free.max_bank_passes,
                capped.max_group_passes, capped.max_bank_passes, capped.capped);
    EXPECT_GT(free.max_group_passes, 2) << name_of(isa) << ": the scenario never needs more than the cap";
    EXPECT_LE(capped.max_group_passes, 2) << name_of(isa);
    EXPECT_LE(capped.max_bank_passes, 2 * capped.groups) << name_of(isa);
    EXPECT_GT(capped.capped, 0) << name_of(isa);
    EXPECT_EQ(capped.faults, 0) << name_of(isa) << ": a capped solve keeps a usable plan";
  }
}

TEST(VsaMpcBank, ACapAboveWhatEveryTickTookGivesTheUncappedRunBitForBit) {
  for (const LaneInstructionSet isa : {LaneInstructionSet::kBest, LaneInstructionSet::kBaseline,
                                       LaneInstructionSet::kScalar}) {
    const BankRun free = run_bank(isa, 0);
    const BankRun at = run_bank(isa, free.max_group_passes);
    ASSERT_EQ(at.commands.size(), free.commands.size());
    EXPECT_EQ(at.capped, free.capped) << name_of(isa);  // max_iterations' only
    long differing = 0;
    for (std::size_t i = 0; i < free.commands.size(); ++i)
      differing += std::memcmp(&at.commands[i], &free.commands[i], sizeof(double)) != 0;
    EXPECT_EQ(differing, 0) << name_of(isa) << ": commands differ from the uncapped run";
    // A cap that binds does change the run (so the comparison above can fail). (One pass
    // below the maximum need not: the last pass of the longest tick may be a retry that
    // changes nothing.)
    const BankRun below = run_bank(isa, 3);
    EXPECT_GT(below.capped, free.capped) << name_of(isa);
    EXPECT_NE(std::memcmp(below.commands.data(), free.commands.data(), free.commands.size() * sizeof(double)), 0)
        << name_of(isa);
  }
}

TEST(VsaMpc, APassCapOutsideItsRangeIsRefused) {
  AwasModel awas;
  VsaMpcSettings s;
  s.weights = default_weights(awas);
  s.max_passes = -1;
  try {
    VsaMpc mpc(awas, s);
    ADD_FAILURE() << "a negative max_passes was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_passes must be >= 0"), std::string::npos) << e.what();
  }
}
