// VsaMpc as a component: faults never give NaN, limits hold under aggressive references,
// free stiffness stays bounded over a long run, and the per-tick budget does not cost
// tracking quality.
#include "both_actuators.hpp"
#include "scenarios.hpp"

#include "vsa/math/awas_model.hpp"
#include "vsa/math/maccepa_model.hpp"
#include "vsa/math/sea_model.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

using namespace sotvsa::vsa;
using namespace sotvsa::vsa::test;

TEST(VsaMpc, ANonFiniteInputRaisesTheFaultAndOutputsAFiniteCommand) {
  AwasModel model;
  VsaMpc mpc(model);
  VsaMpcInput in;
  in.state << 0.0, 0.06, 0.0, 0.0;
  in.torque_ref = 10.0;
  mpc.step(in);
  EXPECT_FALSE(mpc.output().fault);
  const Eigen::Vector2d planned_next = mpc.solver().control(1);
  in.torque_ref = std::nan("");
  const VsaMpcOutput& out = mpc.step(in);
  EXPECT_TRUE(out.fault);
  EXPECT_EQ(out.reason, MpcFault::kNonFiniteInput);
  EXPECT_NE(describe_fault(out).find("a non-finite input"), std::string::npos) << describe_fault(out);
  EXPECT_TRUE(out.control.allFinite());
  EXPECT_TRUE(out.motor_accel.allFinite());
  // The safe command is the next sample of the last good plan.
  EXPECT_NEAR((out.control - planned_next).norm(), 0.0, 1e-12);
  in.torque_ref = 10.0;
  EXPECT_FALSE(mpc.step(in).fault);  // recovers on the next good input
  EXPECT_EQ(describe_fault(mpc.output()), "");
}

TEST(VsaMpc, ChangingTheStiffnessWeightsKeepsTheWarmStart) {
  // Two identical MPCs on identical inputs; one has its stiffness weights set (to the same
  // free-stiffness zeros) between two ticks. Keeping the warm start, it stays bitwise
  // equal to the twin; a reconfiguration would restart it from zero controls.
  AwasModel model;
  VsaMpc a(model), b(model);
  VsaMpcInput in;
  in.state << 0.0, 0.06, 0.0, 0.0;
  in.torque_ref = 10.0;
  for (int i = 0; i < 5; ++i) {
    a.step(in);
    b.step(in);
  }
  b.set_stiffness_weights(0.0, 0.0);
  const Eigen::Vector2d ua = a.step(in).control;
  const Eigen::Vector2d ub = b.step(in).control;
  EXPECT_EQ(ua, ub);
  // The comparison is sensitive: after reset() (what a reconfiguration does) the next
  // control is no longer the twin's.
  b.reset();
  const Eigen::Vector2d ua2 = a.step(in).control;
  const Eigen::Vector2d ub2 = b.step(in).control;
  EXPECT_NE(ua2, ub2);
}

TEST(VsaMpc, ANonFiniteStateWithNoPlanLeftBrakesWithFiniteCommands) {
  AwasModel model;
  VsaMpc mpc(model);
  VsaMpcInput in;
  in.state << 0.0, 0.06, std::nan(""), 0.0;
  for (int i = 0; i < 40; ++i) {
    const VsaMpcOutput& out = mpc.step(in);
    EXPECT_TRUE(out.fault);
    EXPECT_TRUE(out.control.allFinite());
  }
}

TEST(VsaMpc, AModelLimitChangedBetweenTicksIsUsedAtTheNextTick) {
  // The barrier margins and braking deceleration are cached from the model's ranges;
  // a limit set from Lua between two ticks must reach the next solve.
  AwasModel model;
  VsaMpc mpc(model);
  VsaMpcInput in;
  in.state = Eigen::Vector4d(0.0, 0.06, 0.0, 0.0);
  in.torque_ref = 5.0;
  mpc.step(in);
  const double margin = default_weights(model).accel_barrier_margin;
  EXPECT_DOUBLE_EQ(mpc.problem().braking_accel()[0], 2000.0 - margin * 4000.0);
  model.set_parameter("x1_accel_max", 1000.0);
  mpc.step(in);
  EXPECT_DOUBLE_EQ(mpc.problem().margins().control_eps[0], margin * 2000.0);
  EXPECT_DOUBLE_EQ(mpc.problem().braking_accel()[0], 1000.0 - margin * 2000.0);
  EXPECT_DOUBLE_EQ(mpc.problem().bounds().control_max[0], 1000.0);
  EXPECT_DOUBLE_EQ(mpc.problem().margins().control_free_max[0], 1000.0 - margin * 2000.0);
  EXPECT_LE(std::abs(mpc.output().control[0]), 1000.0);
  // New barrier margins in the weights resize the barriers too.
  VsaMpcSettings s = mpc.settings();
  s.weights.accel_barrier_margin = 0.3;
  s.weights.barrier_margin = 0.1;
  mpc.configure(s);
  mpc.step(in);
  EXPECT_DOUBLE_EQ(mpc.problem().margins().control_eps[0], 0.3 * 2000.0);
  EXPECT_DOUBLE_EQ(mpc.problem().braking_accel()[0], 1000.0 - 0.3 * 2000.0);
  EXPECT_DOUBLE_EQ(mpc.problem().margins().state_eps[0], 0.1 * (model.limits().x1_max - model.limits().x1_min));
}

TEST(VsaMpc, ConfigurationRejectsBadSettingsWithAClearMessage) {
  AwasModel model;
  VsaMpc mpc(model);
  VsaMpcSettings s = mpc.settings();
  s.horizon = 100;
  try {
    mpc.configure(s);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("horizon"), std::string::npos);
  }
  s = mpc.settings();
  s.weights.control[0] = 0.0;
  EXPECT_THROW(mpc.configure(s), std::invalid_argument);
}

// Aggressive references against an environment (the link pushes on a 2000 N m/rad
// spring with 300 N m s/rad damping, so that large torques can be held: on the free
// link they would accelerate it past the motor's rate limit; the damping keeps the
// link's own speed, ~ 600 N m / 300 = 2 rad/s, below the motor's 6 rad/s so that the
// motor can always keep the deflection in bounds): a +-300 N m square wave
// at 5 Hz on AwAS (capacity k r^2 sin(2 phi_max) = 479 N m at full stiffness r = 0.1 m,
// 172 N m at the nominal r = 0.06 m) and +-200 N m on MACCEPA (142 N m at P = 0.1 m and
// the deflection limit, 262 N m at P = 0.2 m), plus a 20 N m sinusoidal disturbance.
// Both references exceed what the actuator can give within the stiffness motor's rate,
// so the MPC is driven into its deflection and rate limits: the barrier must keep every
// limit, the loop must stay finite, and no tick may fault.
class AggressiveReferences : public BothActuators {};

TEST_P(AggressiveReferences, LimitsAreNeverCrossed) {
  // At the model's motor-1 rate (6 rad/s) and at the HRP-2 joints' 13 (hrp2.actuator_sizes,
  // docs/actuators.md), whose stopping distance at the braking barrier's 1200 rad/s^2 is
  // 0.070 rad, three times the AwAS barrier's margin.
  for (const double rate : {0.0, 13.0}) {
    AwasModel awas;
    MaccepaModel maccepa;
    ActuatorModel& model = GetParam() == 0 ? static_cast<ActuatorModel&>(awas) : maccepa;
    if (rate > 0.0) model.set_parameter("x1_rate_max", rate);
    SCOPED_TRACE("motor 1 at " + std::to_string(model.limits().x1_rate_max) + " rad/s");
    const double amplitude = GetParam() == 0 ? 300.0 : 200.0;
    JointLoop loop(model, default_settings(model));
    Scenario s;
    s.duration = 0.3;
    s.torque_ref = [&](double t) { return std::fmod(t, 0.2) < 0.1 ? amplitude : -amplitude; };
    s.environment = [](double q, double q_rate) { return -2000.0 * q - 300.0 * q_rate; };
    s.external = [](double t) { return 20.0 * std::sin(300 * t); };
    const Trace tr = run_scenario(loop, s, nominal_x2(model));
    const ActuatorLimits& l = model.limits();
    double worst_x1 = 0, worst_x2_margin = 1, worst_rate = 0;
    for (std::size_t i = 0; i < tr.x1.size(); ++i) {
      worst_x1 = std::max(worst_x1, std::abs(tr.x1[i]) / l.x1_max);
      worst_x2_margin = std::min({worst_x2_margin, tr.x2[i] - l.x2_min, l.x2_max - tr.x2[i]});
      // each side against its own limit (MACCEPA lowers its pretension faster than it raises it)
      worst_rate = std::max({worst_rate, tr.x2_rate[i] / l.x2_rate_max, -tr.x2_rate[i] / l.x2_rate_down_max});
    }
    std::printf("         %s, motor 1 at %.0f rad/s: max |x1|/limit %.3f, min x2 margin %.4f m, max |x2'|/limit %.3f, "
                "faults %ld\n",
                std::string(model.name()).c_str(), l.x1_rate_max, worst_x1, worst_x2_margin, worst_rate,
                std::count(tr.faults.begin(), tr.faults.end(), true));
    EXPECT_FALSE(tr.non_finite);
    EXPECT_FALSE(tr.limit_violated);
    EXPECT_LT(worst_x1, 1.0);
    EXPECT_GT(worst_x2_margin, 0.0);
    EXPECT_LE(worst_rate, 1.0);
    EXPECT_EQ(std::count(tr.faults.begin(), tr.faults.end(), true), 0);
    EXPECT_GT(worst_x1, 0.5) << "the references were not aggressive enough to test the barrier";
  }
}

SOTVSA_FOR_BOTH_ACTUATORS(AggressiveReferences);

// The iso-torque trap (docs/actuators.md): with free stiffness, torque-only tracking has
// a curve of equally good states. Over 1 s of zero-mean pulses (+-10 N m, so the link
// does not run away) the stiffness coordinate must stay out of the barrier zones and end
// near its nominal value.
class FreeStiffness : public BothActuators {};

TEST_P(FreeStiffness, StaysBoundedOverALongRun) {
  const ActuatorModel& model = actuator();
  JointLoop loop(model, default_settings(model));
  Scenario s;
  s.duration = 1.0;
  s.torque_ref = [](double t) {
    const double phase = std::fmod(t, 0.08);
    return phase < 0.02 ? 10.0 : (phase < 0.04 ? 0.0 : (phase < 0.06 ? -10.0 : 0.0));
  };
  const Trace tr = run_scenario(loop, s, nominal_x2(model));
  const ActuatorLimits& l = model.limits();
  const double eps = default_settings(model).weights.barrier_margin * (l.x2_max - l.x2_min);
  const auto [lo, hi] = std::minmax_element(tr.x2.begin(), tr.x2.end());
  std::printf("         %s: x2 in [%.4f, %.4f] over 1 s (limits [%.3f, %.3f], nominal %.3f), final %.4f\n",
              std::string(model.name()).c_str(), *lo, *hi, l.x2_min, l.x2_max, nominal_x2(model), tr.x2.back());
  EXPECT_GT(*lo, l.x2_min + eps);
  EXPECT_LT(*hi, l.x2_max - eps);
  EXPECT_NEAR(tr.x2.back(), nominal_x2(model), 0.1 * (l.x2_max - l.x2_min));
  EXPECT_FALSE(tr.limit_violated);
}

SOTVSA_FOR_BOTH_ACTUATORS(FreeStiffness);

// Without the regularisation (no x2 velocity penalty, no nominal pull) the same run
// drifts: the test above is not passing by accident.
TEST(FreeStiffness, WithoutRegularisationAwasDriftsAlongTheIsoTorqueCurve) {
  AwasModel model;
  VsaMpcSettings s = default_settings(model);
  s.weights.velocity[1] = 0.0;
  s.weights.nominal_x2 = 0.0;
  JointLoop loop(model, s);
  Scenario sc = pulse_scenario(0.3);
  const Trace tr = run_scenario(loop, sc, nominal_x2(model));
  const auto [lo, hi] = std::minmax_element(tr.x2.begin(), tr.x2.end());
  std::printf("         unregularised AwAS: x2 in [%.4f, %.4f] over 0.3 s\n", *lo, *hi);
  EXPECT_GT(*hi - *lo, 0.01);  // more than 12 % of the range, against < 3 % regularised
}

// The per-tick budget (defaults: stop when the Newton step is below 1e-3 of the
// acceleration limits, cap 50) tracks as well as an unconstrained solve (cap 1000, cost
// tolerance 1e-14, no step tolerance) on the pulse train, the hardest case.
class Budget : public BothActuators {};

TEST_P(Budget, TrackingEqualsTheUnconstrainedBudgetSolve) {
  const ActuatorModel& model = actuator();
  const VsaMpcSettings tight = converged_settings(model, 1000, 1e-14);
  JointLoop fast_loop(model, default_settings(model)), tight_loop(model, tight);
  const Trace fast = run_scenario(fast_loop, pulse_scenario(), nominal_x2(model));
  const Trace slow = run_scenario(tight_loop, pulse_scenario(), nominal_x2(model));
  const ErrorMetrics ef = error_metrics(fast.time, fast.reference, fast.torque, 0, 1);
  const ErrorMetrics es = error_metrics(slow.time, slow.reference, slow.torque, 0, 1);
  const SolverMetrics sf = solver_metrics(fast.iterations, fast.solve_us, fast.faults);
  const SolverMetrics ss = solver_metrics(slow.iterations, slow.solve_us, slow.faults);
  double worst = 0;
  for (std::size_t i = 0; i < fast.torque.size(); ++i) worst = std::max(worst, std::abs(fast.torque[i] - slow.torque[i]));
  std::printf("BUDGET | %-7s | default: rms %.4f, %.2f it/tick (max %d) | unconstrained: rms %.4f, %.2f it/tick "
              "(max %d) | max |tau difference| %.4f N m\n",
              std::string(model.name()).c_str(), ef.rms, sf.mean_iterations, sf.max_iterations, es.rms,
              ss.mean_iterations, ss.max_iterations, worst);
  EXPECT_LT(std::abs(ef.rms - es.rms), 0.01 * es.rms);  // RMS within 1 %
  EXPECT_LT(worst, 0.1);                                // and sample by sample within 1 % of a pulse
}

SOTVSA_FOR_BOTH_ACTUATORS(Budget);

TEST(VsaMpc, ASeriesElasticActuatorWorksThroughTheSameInterface) {
  SeaModel model;
  JointLoop loop(model, default_settings(model));
  const std::vector<StepMetrics> steps = [&] {
    const Trace tr = run_scenario(loop, pulse_scenario(0.044), 0.0);
    return step_metrics(tr.time, tr.reference, tr.torque, 1.0);
  }();
  ASSERT_EQ(steps.size(), 2u);
  for (const auto& st : steps) {
    EXPECT_GT(st.rise_time, 0.0);
    EXPECT_LT(st.settle_error, 0.1);
  }
}

// MACCEPA's default pretension-motor weight (10x the generic rule, vsa_mpc.cpp) must not
// cost tracking against the generic rule, on the pulse train and on A.1 with preview,
// and must save iterations where it was chosen: with the acceleration barrier's C^2 part
// alone (its smooth part, added later, removes the same creep; the next test).
TEST(DefaultWeights, MaccepaPretensionWeightKeepsTheTrackingOfTheGenericRule) {
  MaccepaModel model;
  VsaMpcSettings flat = default_settings(model);
  flat.weights.accel_barrier_curvature.setZero();
  VsaMpcSettings generic = flat;
  generic.weights.control[1] /= 10.0;
  for (const bool pulses : {true, false}) {
    const Scenario sc = pulses ? pulse_scenario() : polynomial_scenario(true);
    JointLoop now_loop(model, flat), generic_loop(model, generic);
    const Trace now = run_scenario(now_loop, sc, nominal_x2(model));
    const Trace old = run_scenario(generic_loop, sc, nominal_x2(model));
    const double t1 = sc.duration;
    const ErrorMetrics en = error_metrics(now.time, now.reference, now.torque, 0, t1);
    const ErrorMetrics eo = error_metrics(old.time, old.reference, old.torque, 0, t1);
    const SolverMetrics sn = solver_metrics(now.iterations, now.solve_us, now.faults);
    const SolverMetrics so = solver_metrics(old.iterations, old.solve_us, old.faults);
    std::printf("WEIGHTS | MACCEPA %s | pretension weight x10: rms %.4f, %.2f it/tick | generic: rms %.4f, %.2f "
                "it/tick\n",
                pulses ? "pulses" : "A.1+preview", en.rms, sn.mean_iterations, eo.rms, so.mean_iterations);
    EXPECT_LT(en.rms, 1.005 * eo.rms);  // no worse than the generic rule, to 0.5 %
    EXPECT_LT(sn.mean_iterations, so.mean_iterations);
  }
}

// The acceleration barrier's smooth part (barrier.hpp, on the stiffness motor by default)
// against the C^2 barrier alone, on the pulse train and on A.1 (as the paper: no preview),
// both actuators. Without it, a reference step or ramp that pulls the stiffness motor just
// past its barrier's flat onset makes Newton creep: A.1 took 2.4-2.7 iterations per tick
// and the pulse train hit the 50-iteration cap. With it: fewer iterations on average, a
// lower worst tick, and the tracking within 2 % (the design's budget for the change:
// measured +1.0 % on AwAS's pulses, whose free stiffness now softens 13 % instead of 2 %).
TEST(AccelerationBarrier, ItsSmoothPartStopsNewtonCreepingAtTheOnsetAndKeepsTheTracking) {
  AwasModel awas;
  MaccepaModel maccepa;
  for (const ActuatorModel* model : {static_cast<const ActuatorModel*>(&awas), static_cast<const ActuatorModel*>(&maccepa)}) {
    VsaMpcSettings flat = default_settings(*model);
    flat.weights.accel_barrier_curvature.setZero();
    for (const bool pulses : {true, false}) {
      const Scenario sc = pulses ? pulse_scenario() : polynomial_scenario(false);
      JointLoop smooth_loop(*model, default_settings(*model)), flat_loop(*model, flat);
      const Trace sm = run_scenario(smooth_loop, sc, nominal_x2(*model));
      const Trace fl = run_scenario(flat_loop, sc, nominal_x2(*model));
      const ErrorMetrics es = error_metrics(sm.time, sm.reference, sm.torque, 0, sc.duration);
      const ErrorMetrics ef = error_metrics(fl.time, fl.reference, fl.torque, 0, sc.duration);
      const SolverMetrics ss = solver_metrics(sm.iterations, sm.solve_us, sm.faults);
      const SolverMetrics sf = solver_metrics(fl.iterations, fl.solve_us, fl.faults);
      std::printf("ACCEL BARRIER | %-7s %-6s | smooth part: rms %.4f, %.2f it/tick (max %d) | C2 alone: rms %.4f, "
                  "%.2f it/tick (max %d)\n",
                  std::string(model->name()).c_str(), pulses ? "pulses" : "A.1", es.rms, ss.mean_iterations,
                  ss.max_iterations, ef.rms, sf.mean_iterations, sf.max_iterations);
      EXPECT_LT(ss.mean_iterations, sf.mean_iterations);
      EXPECT_LT(ss.max_iterations, sf.max_iterations);
      EXPECT_LT(es.rms, 1.02 * ef.rms);
      EXPECT_EQ(ss.faults, 0);
    }
  }
}

// The MPC as deployed (default settings, warm-started, one solve per tick) brings a
// perturbed spring back: the stability test's policy is solved to convergence, this one
// is the loop as it runs.
TEST(DefaultSettings, TheDeployedLoopRecoversFromASpringPerturbation) {
  AwasModel awas;
  MaccepaModel maccepa;
  for (const ActuatorModel* model : {static_cast<const ActuatorModel*>(&awas), static_cast<const ActuatorModel*>(&maccepa)}) {
    for (const double dx1 : {1e-5, 1e-3}) {
      JointLoop loop(*model, default_settings(*model));
      Scenario sc;
      sc.duration = 0.2;
      sc.torque_ref = [](double) { return 5.0; };
      sc.external = [](double) { return -5.0; };  // the link balanced: an equilibrium to return to
      // Start at the deflection that gives 5 N m at rest, plus dx1.
      double lo = 0.0, hi = model->limits().x1_max;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        (model->torque(mid, nominal_x2(*model)) < 5.0 ? lo : hi) = mid;
      }
      sc.initial_x1 = 0.5 * (lo + hi) + dx1;
      const Trace tr = run_scenario(loop, sc, nominal_x2(*model));
      const double first = std::abs(tr.torque.front() - 5.0);
      double last = 0.0;
      for (std::size_t i = tr.torque.size() / 2; i < tr.torque.size(); ++i) last = std::max(last, std::abs(tr.torque[i] - 5.0));
      std::printf("DECAY | %-7s | dx1 %.0e rad: |tau error| %.2e N m at start, at most %.2e over the last 100 ms\n",
                  std::string(model->name()).c_str(), dx1, first, last);
      EXPECT_GT(first, 1e-3 * dx1 * model->stiffness(0.0, nominal_x2(*model)));  // the perturbation is there
      EXPECT_LT(last, 1e-3 * first + 1e-9);                                       // and is gone
    }
  }
}

// Bound relaxation (VsaMpc::set_bounds_for): when the measured state cannot stop within
// a limit even braking at the fallback deceleration, that solve's bound moves just past
// the state's reach. The tracking cost then pulls the plan into the slack; if the next
// solve were given the slack again, the bound would ratchet outward tick after tick
// (found with AwAS driven into its deflection limit: x1 reached 1.41 times its limit).
// Property: on consecutive relaxed solves, a bound whose previous value the new reach
// stays within does not move outward. The aggressive AwAS scenario holds x1 near its
// upper limit; once x1 is past 92 % of it, the limit is lowered by 10 % (a parameter set
// between two ticks) with the state beyond it, so x1's upper bound and braking bound are relaxed on many
// ticks while the 300 N m reference pulls outward. (Until session 15 the scenario alone
// relaxed them: with the braking barrier on the terminal knot only, the MPC's own plans
// ran past their braking points. At every knot they no longer do.)
TEST(VsaMpc, ARelaxedBoundNeverMovesOutwardWhileTheStateStaysWithinIt) {
  AwasModel model;
  JointLoop loop(model, default_settings(model), 1);
  loop.reset(0.0, nominal_x2(model));
  const double x1_max_start = model.limits().x1_max;
  double last_state_max = x1_max_start, last_stop_max = x1_max_start;
  int relaxed_ticks = 0, checked = 0;
  double worst_x1 = 0.0;
  bool lowered = false;
  for (int i = 0; i < 3000; ++i) {
    const double t = i * 1e-4;
    if (!lowered && loop.plant().output().spring_state[0] > 0.92 * x1_max_start) {
      lowered = true;
      model.set_parameter("x1_max", 0.9 * x1_max_start);
      last_state_max = last_stop_max = model.limits().x1_max;  // the last solve was not relaxed
    }
    const double x1_max = model.limits().x1_max;
    const PlantOutput& y = loop.plant().output();
    const double ext = 20.0 * std::sin(300 * t) - 2000.0 * y.q - 300.0 * y.q_rate;
    const Eigen::Vector4d x = y.spring_state;
    loop.step(std::fmod(t, 0.2) < 0.1 ? 300.0 : -300.0, NAN, ext, 0.0);
    const VsaBounds& b = loop.mpc().problem().bounds();
    const double v = std::max(x[2], 0.0);
    const double reach = x[0] + v * v / (2.0 * loop.mpc().problem().fallback_accel()[0]);
    const double stop = x[0] + v * v / (2.0 * loop.mpc().problem().braking_accel()[0]);
    if (b.state_max[0] > x1_max || b.stop_max[0] > x1_max) ++relaxed_ticks;
    if (last_state_max > x1_max && b.state_max[0] > x1_max && reach < last_state_max - 1e-3 * x1_max) {
      EXPECT_LE(b.state_max[0], last_state_max) << "tick " << i;
      ++checked;
    }
    if (last_stop_max > x1_max && b.stop_max[0] > x1_max && stop < last_stop_max - 1e-3 * x1_max) {
      EXPECT_LE(b.stop_max[0], last_stop_max) << "tick " << i;
      ++checked;
    }
    last_state_max = b.state_max[0];
    last_stop_max = b.stop_max[0];
    worst_x1 = std::max(worst_x1, std::abs(loop.plant().output().spring_state[0]));
  }
  std::printf("         relaxed on %d ticks, %d checked, max |x1| %.4f rad (limit %.3f, then %.3f)\n", relaxed_ticks,
              checked, worst_x1, x1_max_start, model.limits().x1_max);
  ASSERT_TRUE(lowered) << "x1 never came near its limit";
  EXPECT_GT(checked, 10) << "the scenario no longer exercises the relaxation";
  EXPECT_LT(worst_x1, x1_max_start);
}

// MACCEPA's pretension rate is asymmetric (0.1 m/s raising K, 0.7 m/s lowering it): the
// MPC's box and barrier carry both bounds. A stiffness step down from 400 to 60 N m/rad
// and back up, at zero torque: every tick's x2' stays within [-0.7, 0.1] m/s, the way
// down uses the fast side (well past the slow side's 0.1 m/s, which a symmetric bound
// would keep), and the way up never passes 0.1 m/s.
TEST(VsaMpc, MaccepaLowersItsStiffnessAtTheFastRateAndRaisesItWithinTheSlowOne) {
  MaccepaModel model;
  const ActuatorLimits& l = model.limits();
  VsaMpcSettings s = default_settings(model);
  const double k0 = model.stiffness(0.0, nominal_x2(model));
  s.weights.stiffness = 10.0 / (k0 * k0);  // the bank entity's default w_K
  s.weights.terminal_stiffness = 10.0 * s.weights.stiffness;
  JointLoop loop(model, s);
  const double x2_high = 400.0 / model.stiffness(0.0, 1.0);  // K linear in P at x1 = 0
  loop.reset(0.0, x2_high);
  double down_min = 0.0, up_max = 0.0, k_low = 1e9, k_down_end = 0.0, k_up_end = 0.0;
  for (int i = 0; i < 8000; ++i) {  // 0.4 s down, 0.4 s up
    const double k_ref = i < 4000 ? 60.0 : 400.0;
    const JointSample& out = loop.step(0.0, k_ref);
    ASSERT_FALSE(out.fault) << "tick " << i;
    const double v = out.spring_state[3];
    ASSERT_LE(v, l.x2_rate_max + 1e-12) << "tick " << i;
    ASSERT_GE(v, -l.x2_rate_down_max - 1e-12) << "tick " << i;
    if (i < 4000) {
      down_min = std::min(down_min, v);
      k_low = std::min(k_low, out.stiffness);
      k_down_end = out.stiffness;
    } else {
      up_max = std::max(up_max, v);
      k_up_end = out.stiffness;
    }
  }
  std::printf("         MACCEPA: x2' down to %.3f m/s (limit -%.1f), up to %.3f m/s (limit %.1f); K down to %.1f "
              "(lowest), %.1f after 0.4 s; back up to %.1f after 0.4 s\n",
              down_min, l.x2_rate_down_max, up_max, l.x2_rate_max, k_low, k_down_end, k_up_end);
  EXPECT_LT(down_min, -3.0 * l.x2_rate_max) << "the way down did not use the fast side";
  EXPECT_GT(up_max, 0.5 * l.x2_rate_max) << "the way up did not move";
  // Down by 340 N m/rad within 0.4 s: P fell 0.145 m, which at the slow side's 0.1 m/s
  // would take 1.45 s (K 306 after 0.4 s). It settles at K*: the pull toward mid-range x2
  // is off while a stiffness is tracked (with it, 75 for 60).
  EXPECT_NEAR(k_down_end, 60.0, 0.05 * 60.0);
  EXPECT_GT(k_low, 0.0);                // it overshoots (the 35 ms braking at 20 m/s^2 is past the
                                        // 2.5 ms horizon), not to the end stop
  // 0.4 s at 0.1 m/s raises P by at most 0.04 m, K by 94 N m/rad: the slow side binds
  EXPECT_LE(k_up_end, k_down_end + 0.4 * l.x2_rate_max * model.stiffness(0.0, 1.0) + 1.0);
}

// A stiffness reference previewed like the torque's: K*_t = K* + (d K*/dt) t dt over the
// horizon. With only the stiffness weight on, each knot's cost is w_K (K(x) - K*_t)^2
// (closed form), and the MPC's problem gets the rate from VsaMpcInput::stiffness_ref_rate.
TEST(VsaMpc, TheStiffnessReferenceIsPreviewedWithItsRate) {
  AwasModel model;
  VsaProblem problem(model, 1e-4);
  VsaCostWeights w;
  w.torque = 0.0;
  w.terminal_torque = 0.0;
  w.stiffness = 2.0;
  w.terminal_stiffness = 3.0;
  w.control.setZero();
  w.nominal_x2 = 0.0;
  w.accel_barrier_curvature.setZero();
  problem.set_weights(w);
  const double k_ref = 700.0, k_rate = 5e4;  // N m/rad, N m/rad/s
  problem.set_reference(0.0, k_ref, 0.0, 25, k_rate);
  VsaProblem::State x;
  x << 0.01, 0.06, 0.0, 0.0;
  const VsaProblem::Control u = VsaProblem::Control::Zero();
  const double K = model.stiffness(x[0], x[1]);
  for (int t : {0, 1, 10, 24}) {
    VsaProblem::KnotData d;
    const double e = K - (k_ref + k_rate * t * 1e-4);
    EXPECT_NEAR(problem.running_cost(t, x, u, d), 2.0 * e * e, 1e-9 * (1 + 2.0 * e * e)) << "knot " << t;
    EXPECT_DOUBLE_EQ(problem.stiffness_ref(t), k_ref + k_rate * t * 1e-4);
  }
  VsaProblem::KnotData d;
  const double e_T = K - (k_ref + k_rate * 25 * 1e-4);
  EXPECT_NEAR(problem.terminal_cost(x, d), 3.0 * e_T * e_T, 1e-9 * (1 + 3.0 * e_T * e_T));
  // Through the MPC: the input's rate reaches the problem, and is ignored while free.
  VsaMpc mpc(model);
  mpc.set_stiffness_weights(1e-5, 1e-4);
  VsaMpcInput in;
  in.state << 0.0, 0.06, 0.0, 0.0;
  in.stiffness_ref = 720.0;
  in.stiffness_ref_rate = 1e4;
  mpc.step(in);
  EXPECT_DOUBLE_EQ(mpc.problem().stiffness_ref_step(), 1e4 * mpc.settings().dt);
  in.stiffness_ref = std::nan("");
  mpc.step(in);
  EXPECT_DOUBLE_EQ(mpc.problem().stiffness_ref_step(), 0.0);
}
