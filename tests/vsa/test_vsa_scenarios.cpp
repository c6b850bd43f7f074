// The paper's single-actuator experiments (§V-A) in closed loop at 10 kHz, the MPC
// re-solved every tick, for AwAS and MACCEPA. Each test prints its metrics line
// ("METRICS ...") for the report. Bounds are derived from the physics in the comments.
//
// Physics used below (docs/actuators.md parameters, motor limits 2000 rad/s^2, 6 rad/s):
// * AwAS at r = 0.06 m: K0 = 2 k r^2 = 720 N m/rad, so 10 N m needs dx1 = 0.0139 rad;
//   the motor moves that rest-to-rest in no less than 2 sqrt(dx1 / a_max) = 5.3 ms, and
//   can reach 97 % of it (without stopping) no sooner than sqrt(2 * 0.97 dx1 / a_max)
//   = 3.7 ms. No controller can beat the latter; a good one is within ~2x the former.
// * MACCEPA at P = 0.1 m: K0 = k B C P / (C - B) = 235 N m/rad: dx1 = 0.043 rad, so
//   rest-to-rest 9.3 ms; the torque curve bends (tau/x1 falls 4 % by 0.043 rad).
// * A linear 2nd-order loop with the LQR's damping 1/sqrt(2) overshoots 4.3 %; the short
//   horizon and the saturations may add some: 10 % is the bound of "stable and damped".
#include "both_actuators.hpp"
#include "scenarios.hpp"

#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

using namespace sotvsa::vsa;
using namespace sotvsa::vsa::test;

namespace {

void print_metrics(const char* scenario, const ActuatorModel& model, const Trace& tr, double rise,
                   double overshoot, double recovery, double settle = 0.0) {
  const ErrorMetrics e = error_metrics(tr.time, tr.reference, tr.torque, 0.0, 1e9);
  const SolverMetrics s = solver_metrics(tr.iterations, tr.solve_us, tr.faults);
  std::printf(
      "METRICS | %-24s | %-7s | rise %5.2f ms | overshoot %4.1f %% | settled err %.4f | rms %.3f | peak %.3f | "
      "recovery %5.2f ms | it/tick %.2f (max %d) | solve median %.1f us, mean %.1f, max %.0f | faults %d\n",
      scenario, std::string(model.name()).c_str(), rise * 1e3, overshoot * 100, settle, e.rms, e.peak,
      recovery * 1e3, s.mean_iterations, s.max_iterations, s.median_solve_us, s.mean_solve_us, s.max_solve_us,
      s.faults);
}

double worst_settle(const std::vector<StepMetrics>& steps) {
  double w = 0;
  for (const auto& s : steps) w = std::max(w, s.settle_error);
  return w;
}

struct PulseResult {
  Trace trace;
  std::vector<StepMetrics> steps;
};

PulseResult run_pulses(const ActuatorModel& model, VsaMpcSettings settings, double stiffness_ref = NAN) {
  JointLoop loop(model, settings);
  Scenario s = pulse_scenario();
  s.stiffness_ref = stiffness_ref;
  PulseResult r;
  r.trace = run_scenario(loop, s, nominal_x2(model));
  r.steps = step_metrics(r.trace.time, r.trace.reference, r.trace.torque, 1.0);
  return r;
}

double worst_rise(const std::vector<StepMetrics>& steps) {
  double w = 0;
  for (const auto& s : steps) w = s.rise_time < 0 ? 1e9 : std::max(w, s.rise_time);
  return w;
}
double worst_overshoot(const std::vector<StepMetrics>& steps) {
  double w = 0;
  for (const auto& s : steps) w = std::max(w, s.overshoot);
  return w;
}

// Scenario A.2 with the default MPC, its metrics printed.
PulseResult run_pulse_train(const ActuatorModel& model) {
  const PulseResult r = run_pulses(model, default_settings(model));
  print_metrics("A.2 pulse train", model, r.trace, worst_rise(r.steps), worst_overshoot(r.steps), 0, worst_settle(r.steps));
  return r;
}

// What every actuator's pulse train must be before its steps are judged: six steps (three
// pulses, up and down), finite, inside the limits.
::testing::AssertionResult six_steps_within_the_limits(const PulseResult& r) {
  if (r.steps.size() != 6u) return ::testing::AssertionFailure() << r.steps.size() << " steps, not 6";
  if (r.trace.non_finite) return ::testing::AssertionFailure() << "a non-finite torque or control";
  if (r.trace.limit_violated) return ::testing::AssertionFailure() << "a limit was crossed";
  return ::testing::AssertionSuccess();
}

// The least time motor 1 takes from rest to rest to deflect the spring for 10 N m at the
// nominal stiffness.
double rest_to_rest_for_10_nm(const ActuatorModel& model) {
  const double dx1 = 10.0 / model.stiffness(0.0, nominal_x2(model));
  return min_move_time(dx1, model.limits().x1_accel_max, model.limits().x1_rate_max);
}

}  // namespace

TEST(ScenarioA2, AwasReaches97PercentOfEachPulseNearTheMotorLimitAndSettles) {
  AwasModel model;
  const PulseResult r = run_pulse_train(model);
  ASSERT_TRUE(six_steps_within_the_limits(r));
  const double dx1 = 10.0 / model.stiffness(0.0, nominal_x2(model));
  const double floor = std::sqrt(2 * 0.97 * dx1 / model.limits().x1_accel_max);
  const double rest_to_rest = rest_to_rest_for_10_nm(model);
  for (const StepMetrics& st : r.steps) {
    EXPECT_GT(st.rise_time, floor) << "faster than the motor allows: the plant ignores its limits";
    EXPECT_LT(st.rise_time, 2.0 * rest_to_rest) << "step at " << st.time;
    EXPECT_LT(st.overshoot, 0.10) << "step at " << st.time;
    // Settled: the last 4 ms of each 20 ms segment within 1 % of the 10 N m step.
    EXPECT_LT(st.settle_error, 0.1) << "step at " << st.time;
  }
}

TEST(ScenarioA2, MaccepaConvergesToEachPulse) {
  MaccepaModel model;
  const PulseResult r = run_pulse_train(model);
  ASSERT_TRUE(six_steps_within_the_limits(r));
  const double rest_to_rest = rest_to_rest_for_10_nm(model);
  for (const StepMetrics& st : r.steps) {
    // The paper: "slower convergence": reached within a pulse (20 ms), settled to 3 %.
    EXPECT_GT(st.rise_time, 0.0) << "never reached 97 % in the pulse at " << st.time;
    EXPECT_LT(st.rise_time, 2.0 * rest_to_rest) << "step at " << st.time;
    EXPECT_LT(st.settle_error, 0.3) << "step at " << st.time;
    EXPECT_LT(st.overshoot, 0.10) << "step at " << st.time;
  }
}

// A.1: with the reference's slope previewed over the horizon, the lag of a ramp goes
// away; what is left is of the order of one tick of the reference's slope
// (1000 N m/s * 1e-4 s = 0.1 N m), plus the error of extrapolating the curve linearly
// over the horizon (0.5 * 6e4 N m/s^2 * (2.5 ms)^2 = 0.19 N m at its end, less at the
// first sample, which is what is applied).
// Start-up: the reference leaves 0 with a slope of 1000 N m/s while the plant is at
// rest; the motor needs t_a = (1000 / K0) / a_max just to reach the matching x1 rate
// (0.7 ms AwAS, 2.1 ms MACCEPA), lagging by up to 1000 t_a - K0 a_max t_a^2 / 2 =
// 500 t_a (0.35 N m, 1.06 N m); then it catches up at the loop's time constant
// (~1.5 ms). The tracking bound applies after 10 ms; the start-up peak is bounded by
// 1.5 x that lag. The paper's constant-horizon reference (no preview) lags by about the
// loop's time constant times the slope: checked separately, to show what preview buys.
class ScenarioA1 : public BothActuators {};

TEST_P(ScenarioA1, PolynomialIsTrackedWithinATickOfItsSlope) {
  const ActuatorModel& model = actuator();
  JointLoop loop(model, default_settings(model));
  const Trace tr = run_scenario(loop, polynomial_scenario(true), nominal_x2(model));
  const ErrorMetrics after_start = error_metrics(tr.time, tr.reference, tr.torque, 0.010, 1.0);
  const ErrorMetrics start = error_metrics(tr.time, tr.reference, tr.torque, 0.0, 0.010);
  print_metrics("A.1 polynomial+preview", model, tr, 0, 0, 0);
  std::printf("         after 10 ms: rms %.4f peak %.4f N m; start-up peak %.3f N m\n", after_start.rms,
              after_start.peak, start.peak);
  ASSERT_FALSE(tr.non_finite);
  EXPECT_FALSE(tr.limit_violated);
  EXPECT_LT(after_start.rms, 0.05);   // half a tick of slope
  EXPECT_LT(after_start.peak, 0.1);   // one tick of slope
  const double t_a = (1000.0 / model.stiffness(0.0, nominal_x2(model))) / model.limits().x1_accel_max;
  EXPECT_LT(start.peak, 1.5 * 500.0 * t_a);
}

TEST_P(ScenarioA1, WithoutPreviewThePolynomialLagsByAboutTheLoopTimeConstant) {
  const ActuatorModel& model = actuator();
  JointLoop loop(model, default_settings(model));
  const Trace tr = run_scenario(loop, polynomial_scenario(false), nominal_x2(model));
  const ErrorMetrics e = error_metrics(tr.time, tr.reference, tr.torque, 0.005, 1.0);
  print_metrics("A.1 polynomial", model, tr, 0, 0, 0);
  ASSERT_FALSE(tr.non_finite);
  // Slope up to 1000 N m/s, loop time constant ~1-2 ms (bandwidth 1000 rad/s): a lag of
  // 1-2 N m at the steepest point, much less elsewhere. Bounded, and worse than preview.
  EXPECT_LT(e.peak, 3.0);
  EXPECT_GT(e.peak, 0.1);
}

SOTVSA_FOR_BOTH_ACTUATORS(ScenarioA1);

// A.3: a 5 N m static torque on the link at 30 ms. The torque is measured at the spring,
// so the disturbance reaches it only through the link's acceleration (5 / 0.45 =
// 11 rad/s^2) moving x1; the MPC rejects it at its own bandwidth. Recovered: back within
// 2 % (0.1 N m) of the reference, within a pulse's rise time (10 ms).
class ScenarioA3 : public ::testing::TestWithParam<std::tuple<int, bool>> {};

TEST_P(ScenarioA3, StaticDisturbanceIsRejected) {
  AwasModel awas;
  MaccepaModel maccepa;
  const auto [which, feedforward] = GetParam();
  const ActuatorModel& model = which == 0 ? static_cast<const ActuatorModel&>(awas) : maccepa;
  JointLoop loop(model, default_settings(model));
  loop.set_link_feedforward(feedforward);
  const Scenario s = disturbance_scenario(model, nominal_x2(model));
  const Trace tr = run_scenario(loop, s, nominal_x2(model));
  const double recovery = recovery_time(tr.time, tr.reference, tr.torque, 0.03, 0.1);
  const ErrorMetrics after = error_metrics(tr.time, tr.reference, tr.torque, 0.03, 1.0);
  print_metrics(feedforward ? "A.3 disturbance (ff)" : "A.3 disturbance (no ff)", model, tr, 0, 0, recovery);
  // For the report: how long to come back within 2 mN m (the 0.1 N m band is never left).
  const double fine_recovery = recovery_time(tr.time, tr.reference, tr.torque, 0.03, 0.002);
  std::printf("         peak deviation after the disturbance %.4f N m; back within 2 mN m after %.2f ms\n",
              after.peak, fine_recovery * 1e3);
  ASSERT_FALSE(tr.non_finite);
  EXPECT_FALSE(tr.limit_violated);
  EXPECT_GE(recovery, 0.0) << "never recovered";
  EXPECT_LT(recovery, 0.010);
  // Before the disturbance the loop holds the reference (it started there).
  const ErrorMetrics before = error_metrics(tr.time, tr.reference, tr.torque, 0.005, 0.0299);
  EXPECT_LT(before.peak, 0.1);
}

// A.3 as the paper sets it up: the 5 N m at the actuator's output, in the measured torque
// (a 5 N m deviation at once). The MPC with its torque-offset observer (1 ms) is back
// within 2 % within a pulse's rise time (10 ms) and holds the reference; without it (the
// paper's cost, no integral action) the 5 N m offset stays.
class ScenarioA3AtTheOutput : public BothActuators {};

TEST_P(ScenarioA3AtTheOutput, TheObserverRecoversWhereThePlainMpcKeepsTheOffset) {
  const ActuatorModel& model = actuator();
  const Scenario s = disturbance_scenario(model, nominal_x2(model), true);
  VsaMpcSettings observing = default_settings(model);
  observing.disturbance_observer_rate = 1000.0;
  JointLoop loop(model, observing), plain(model, default_settings(model));
  const Trace tr = run_scenario(loop, s, nominal_x2(model));
  const Trace tp = run_scenario(plain, s, nominal_x2(model));
  const double recovery = recovery_time(tr.time, tr.reference, tr.torque, 0.03, 0.1);
  print_metrics("A.3 at the output (observer)", model, tr, 0, 0, recovery);
  ASSERT_FALSE(tr.non_finite);
  EXPECT_FALSE(tr.limit_violated);
  EXPECT_GT(error_metrics(tr.time, tr.reference, tr.torque, 0.03, 1.0).peak, 4.9);  // the torque sees it
  EXPECT_GE(recovery, 0.0) << "never recovered";
  EXPECT_LT(recovery, 0.010);
  EXPECT_LT(error_metrics(tr.time, tr.reference, tr.torque, 0.07, 1.0).peak, 1e-3);
  EXPECT_NEAR(tp.torque.back() - tp.reference.back(), 5.0, 1e-3);
  EXPECT_LT(recovery_time(tp.time, tp.reference, tp.torque, 0.03, 0.1), 0.0);  // never back
}

SOTVSA_FOR_BOTH_ACTUATORS(ScenarioA3AtTheOutput);

INSTANTIATE_TEST_SUITE_P(BothActuators, ScenarioA3,
                         ::testing::Combine(::testing::Values(0, 1), ::testing::Bool()),
                         [](const auto& param_info) {
                           return std::string(std::get<0>(param_info.param) == 0 ? "AwAS" : "MACCEPA") +
                                  (std::get<1>(param_info.param) ? "_feedforward" : "_no_feedforward");
                         });

// Fig. 8: the pulse train with free stiffness (w_K = 0) against a constant stiffness
// reference K* = K(0, x2_nominal). Free: the MPC moves x2 at each pulse (the stiffness
// changes) and relaxes it back between pulses; constant: K stays near K* and x2 follows
// the deflection to hold it.
TEST(ScenarioFig8, FreeStiffnessMovesTheStiffnessAtEachPulseConstantStiffnessHoldsIt) {
  AwasModel model;
  const double k_ref = model.stiffness(0.0, nominal_x2(model));
  VsaMpcSettings fixed = default_settings(model);
  fixed.weights.stiffness = 1.0 / (k_ref * k_ref) * 10.0;  // 10 % stiffness error ~ 0.3 N m error
  fixed.weights.terminal_stiffness = fixed.weights.stiffness * 10.0;
  const PulseResult free_run = run_pulses(model, default_settings(model));
  const PulseResult fixed_run = run_pulses(model, fixed, k_ref);
  print_metrics("Fig.8 free stiffness", model, free_run.trace, worst_rise(free_run.steps),
                worst_overshoot(free_run.steps), 0, worst_settle(free_run.steps));
  print_metrics("Fig.8 constant stiffness", model, fixed_run.trace, worst_rise(fixed_run.steps),
                worst_overshoot(fixed_run.steps), 0, worst_settle(fixed_run.steps));
  const auto [fmin, fmax] = std::minmax_element(free_run.trace.stiffness.begin(), free_run.trace.stiffness.end());
  const auto [cmin, cmax] = std::minmax_element(fixed_run.trace.stiffness.begin(), fixed_run.trace.stiffness.end());
  std::printf("         stiffness range free [%.1f, %.1f], constant [%.1f, %.1f], K* %.1f\n", *fmin, *fmax, *cmin,
              *cmax, k_ref);
  // Free: the stiffness moved visibly (> 2 % of K0) somewhere in the run.
  EXPECT_GT(*fmax - *fmin, 0.02 * k_ref);
  // Constant: held within 5 % of K* (the torque term can trade a little of it).
  EXPECT_GT(*cmin, 0.95 * k_ref);
  EXPECT_LT(*cmax, 1.05 * k_ref);
  // Both still track: every pulse reached.
  for (const auto& st : free_run.steps) EXPECT_GT(st.rise_time, 0.0);
  for (const auto& st : fixed_run.steps) EXPECT_GT(st.rise_time, 0.0);
}
