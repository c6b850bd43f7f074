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

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <vector>

using namespace sotvsa::vsa;

namespace {

struct Comparison {
  double max_control_error = 0.0;  // max over ticks and lanes of |u_lane - u_scalar| / accel limit
  double max_torque_error = 0.0;   // of the predicted torque [N m]
  int ticks = 0;
  int iteration_mismatches = 0;
  int fault_mismatches = 0;
  int faults = 0;
  int lane_iterations = 0;
  // How often the rare paths ran (in the scalar reference), so that a test can show it
  // covered them: a regularised backward pass, a backtracked line search, a relaxed
  // bound, a first step from the shifted plan that was refused.
  int regularised = 0, backtracked = 0, relaxed = 0, shifted_refused = 0;
};

// A pulse train per lane (different amplitudes and phases), optionally a stiffness
// reference on lane 1, optionally a non-finite input on lane 2 at `nan_tick`.
Comparison compare(const std::vector<const ActuatorModel*>& models, LaneInstructionSet isa, int ticks,
                   double amplitude, bool stiffness_on_lane1 = false, int nan_tick = -1,
                   bool lane3_starts_at_limits = false) {
  const int n = static_cast<int>(models.size());
  std::vector<VsaMpcSettings> settings(n);
  std::vector<std::unique_ptr<VsaMpc>> scalar;
  std::vector<std::unique_ptr<ActuatorPlant>> plants;
  for (int j = 0; j < n; ++j) {
    settings[j].weights = default_weights(*models[j]);
    scalar.push_back(std::make_unique<VsaMpc>(*models[j], settings[j]));
    plants.push_back(std::make_unique<ActuatorPlant>(*models[j], settings[j].dt));
    const ActuatorLimits& l = models[j]->limits();
    const double x2 = std::isfinite(l.x2_min + l.x2_max) ? 0.5 * (l.x2_min + l.x2_max) : 0.0;
    plants[j]->reset(0.0, x2);
    // At both position limits: every bound of the first solves must be relaxed.
    if (lane3_starts_at_limits && j == 3) plants[j]->reset(l.x1_max, l.x2_min);
  }
  VsaMpcLanes lanes(models, settings, isa);
  std::vector<VsaMpcInput> inputs(n);
  Comparison c;
  for (int tick = 0; tick < ticks; ++tick) {
    for (int j = 0; j < n; ++j) {
      const PlantOutput& y = plants[j]->output();
      VsaMpcInput& in = inputs[j];
      in.state = y.spring_state;
      in.link_rate = y.q_rate;
      in.link_accel = y.q_accel;
      // 10 ms pulses, lane-dependent sign, size and phase: steps every few ms somewhere.
      const int phase = (tick + 37 * j) % 200;
      in.torque_ref = (phase < 100 ? 1.0 : -0.3) * amplitude * (1.0 - 0.15 * j);
      in.torque_ref_rate = 0.0;
      in.stiffness_ref = (stiffness_on_lane1 && j == 1) ? 1.2 * models[j]->stiffness(0.0, y.spring_state[1]) : NAN;
      if (j == 2 && tick == nan_tick) in.torque_ref = NAN;
    }
    lanes.step(inputs);
    for (int j = 0; j < n; ++j) {
      const VsaMpcOutput& s = scalar[j]->step(inputs[j]);
      const VsaMpcOutput& v = lanes.output(j);
      const ActuatorLimits& l = models[j]->limits();
      const double e = std::max(std::abs(s.control[0] - v.control[0]) / l.x1_accel_max,
                                std::abs(s.control[1] - v.control[1]) / l.x2_accel_max);
      c.max_control_error = std::max(c.max_control_error, e);
      c.max_torque_error = std::max(c.max_torque_error, std::abs(s.predicted_torque - v.predicted_torque));
      c.iteration_mismatches += s.stats.iterations != v.stats.iterations;
      c.fault_mismatches += s.fault != v.fault;
      c.faults += v.fault;
      c.lane_iterations += v.stats.iterations;
      c.regularised += s.stats.regularisation > 0.0;
      c.backtracked += s.stats.line_search_trials > s.stats.iterations;
      c.relaxed += s.bounds_relaxed;
      c.shifted_refused += tick > 0 && !s.stats.from_shifted;
      EXPECT_TRUE(v.control.allFinite() && v.motor_accel.allFinite());
      plants[j]->step(s.motor_accel, 0.0);
    }
    ++c.ticks;
  }
  std::printf("    %s, %d lanes, %d ticks: max |du|/limit %.2e, max predicted-torque error %.2e N m, "
              "%d iteration mismatches, %.2f iterations per lane-tick; lane-ticks regularised %d, backtracked %d, "
              "relaxed %d, shifted refused %d\n",
              lanes.instruction_set(), n, ticks, c.max_control_error, c.max_torque_error, c.iteration_mismatches,
              static_cast<double>(c.lane_iterations) / (n * ticks), c.regularised, c.backtracked, c.relaxed,
              c.shifted_refused);
  return c;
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
  for (const auto& lanes : {m.awas_lanes(), m.maccepa_lanes()}) {
    const Comparison c = compare(lanes, LaneInstructionSet::kBaseline, 2000, 10.0, true);
    // Same arithmetic, same order but for a few Eigen reductions: rounding only.
    EXPECT_LT(c.max_control_error, 1e-9);
    EXPECT_LT(c.max_torque_error, 1e-9);
    EXPECT_EQ(c.iteration_mismatches, 0);
    EXPECT_EQ(c.fault_mismatches, 0);
  }
}

TEST(VsaMpcLanes, BestKernelAgreesWithinTheSolverTolerance) {
  Models m;
  for (const auto& lanes : {m.awas_lanes(), m.maccepa_lanes()}) {
    const Comparison c = compare(lanes, LaneInstructionSet::kBest, 2000, 10.0, true);
    // A flipped stopping test moves u by at most one Newton step below the step
    // tolerance (1e-3 of the limit), and the next ticks converge back.
    EXPECT_LT(c.max_control_error, 1e-3);
    EXPECT_LT(c.iteration_mismatches, c.ticks * 4 / 100);
    EXPECT_EQ(c.fault_mismatches, 0);
  }
}

TEST(VsaMpcLanes, AModelWithoutAVectorLawGoesThroughItsOwnEvaluate) {
  Models m;
  const Comparison c = compare({&m.sea[0], &m.sea[1], &m.sea[2]}, LaneInstructionSet::kBaseline, 1000, 5.0);
  EXPECT_LT(c.max_control_error, 1e-9);
  EXPECT_EQ(c.iteration_mismatches, 0);
}

TEST(VsaMpcLanes, ANonFiniteInputFaultsOnlyItsLane) {
  Models m;
  // Lane 2 gets a NaN reference at tick 300: it faults there, as its scalar twin does,
  // and the other lanes' commands stay the scalar ones.
  const Comparison c = compare(m.awas_lanes(), LaneInstructionSet::kBaseline, 600, 10.0, false, 300);
  EXPECT_EQ(c.faults, 1);
  EXPECT_EQ(c.fault_mismatches, 0);
  EXPECT_LT(c.max_control_error, 1e-9);
}

TEST(VsaMpcLanes, ATooHardReferenceHitsTheLimitsAsTheScalarMpcDoes) {
  // 40 N m pulses saturate the motors and drive plans onto the barriers, through the
  // line search's backtracking and Levenberg-Marquardt; lane 3 starts at its position limits,
// so its first solves need relaxed bounds.
  Models m;
  const Comparison c = compare(m.maccepa_lanes(), LaneInstructionSet::kBaseline, 1500, 40.0, false, -1, true);
  EXPECT_LT(c.max_control_error, 1e-9);
  EXPECT_EQ(c.iteration_mismatches, 0);
  EXPECT_EQ(c.fault_mismatches, 0);
  // The paths this test is for did run.
  EXPECT_GT(c.regularised, 0);
  EXPECT_GT(c.backtracked, 0);
  EXPECT_GT(c.relaxed, 0);
  EXPECT_GT(c.shifted_refused, 0);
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
      inputs[j].torque_ref = ((tick + 29 * j) % 200 < 100 ? 6.0 : -2.0) * (models[j] == &m.sea[0] ? 0.5 : 1.0);
    }
    bank.step(inputs);
    for (int j = 0; j < n; ++j) {
      const VsaMpcOutput& s = scalar[j]->step(inputs[j]);
      const ActuatorLimits& l = models[j]->limits();
      worst = std::max(worst, (s.control - bank.output(j).control).cwiseQuotient(
                                  Eigen::Vector2d(l.x1_accel_max, l.x2_accel_max)).lpNorm<Eigen::Infinity>());
      ASSERT_EQ(s.fault, bank.output(j).fault) << "joint " << j << " tick " << tick;
      plants[j]->step(s.motor_accel, 0.0);
    }
  }
  EXPECT_LT(worst, 1e-9);
}
