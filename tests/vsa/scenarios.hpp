// The paper's single-actuator experiments (§V-A) as closed-loop runs of a JointLoop at
// 10 kHz, MPC re-solved every tick, shared by the scenario tests and the benchmarks.
#pragma once

#include "vsa/math/joint_loop.hpp"
#include "vsa/math/tracking_metrics.hpp"

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace sotvsa::vsa::test {

struct Scenario {
  std::string name;
  double duration = 0.1;                        // [s]
  std::function<double(double)> torque_ref;     // tau*(t)
  std::function<double(double)> torque_rate;    // d tau*/dt, or empty (= 0, the paper)
  std::function<double(double)> external;       // tau_ext(t) on the link, or empty
  std::function<double(double)> output;         // tau_out(t) at the actuator's output, or empty
  std::function<double(double, double)> environment;  // tau_env(q, q'), or empty
  double stiffness_ref = std::numeric_limits<double>::quiet_NaN();  // NaN: free
  double initial_x1 = 0.0;                      // spring deflection at t = 0 (at rest)
};

struct Trace {
  std::vector<double> time, reference, torque, stiffness, x1, x2, x1_rate, x2_rate, cost;
  std::vector<int> iterations;
  std::vector<double> solve_us;
  std::vector<bool> faults;
  bool limit_violated = false;
  bool non_finite = false;
};

// Scenario A.1: degree-3 polynomial tau*(t) = 100 (s - 3 s^2 + 2 s^3), s = t / 0.1 s:
// 0 -> +9.6 -> -9.6 -> 0 N m over 100 ms, slope up to 1000 N m/s.
inline Scenario polynomial_scenario(bool preview) {
  Scenario s;
  s.name = "A.1 polynomial";
  s.duration = 0.1;
  s.torque_ref = [](double t) {
    const double x = t / 0.1;
    return 100.0 * (x - 3 * x * x + 2 * x * x * x);
  };
  if (preview) {
    s.torque_rate = [](double t) {
      const double x = t / 0.1;
      return 1000.0 * (1 - 6 * x + 6 * x * x);
    };
  }
  return s;
}

// Scenario A.2: 10 N m pulses, 20 ms on, 20 ms off, the first at 5 ms; 3 pulses.
inline Scenario pulse_scenario(double duration = 0.125) {
  Scenario s;
  s.name = "A.2 pulse train";
  s.duration = duration;
  s.torque_ref = [](double t) { return (t >= 0.005 && std::fmod(t - 0.005, 0.04) < 0.02) ? 10.0 : 0.0; };
  return s;
}

// Scenario A.3: constant 5 N m from rest at that torque, +5 N m from 30 ms on the link
// (at_output false: the spring feels it through the link's motion only) or at the
// actuator's output (true, as the paper: in the measured torque, not in the spring law).
inline Scenario disturbance_scenario(const ActuatorModel& model, double x2, bool at_output = false) {
  Scenario s;
  s.name = at_output ? "A.3 disturbance at the output" : "A.3 disturbance";
  s.duration = 0.08;
  s.torque_ref = [](double) { return 5.0; };
  (at_output ? s.output : s.external) = [](double t) { return t >= 0.03 ? 5.0 : 0.0; };
  // Deflection giving 5 N m at x2 (bisection on the monotone tau(x1) near 0).
  double lo = 0.0, hi = model.limits().x1_max;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (model.torque(mid, x2) < 5.0 ? lo : hi) = mid;
  }
  s.initial_x1 = 0.5 * (lo + hi);
  return s;
}

inline double nominal_x2(const ActuatorModel& model) {
  return 0.5 * (model.limits().x2_min + model.limits().x2_max);
}

inline VsaMpcSettings default_settings(const ActuatorModel& model) {
  VsaMpcSettings s;
  s.weights = default_weights(model);
  return s;
}

// The default MPC solved to convergence: up to max_iterations, stopping only when the
// expected decrease falls below `tolerance`, never on a small step or an exact model (the
// defaults stop where the applied control no longer changes: the per-tick budget).
inline VsaMpcSettings converged_settings(const ActuatorModel& model, int max_iterations, double tolerance) {
  VsaMpcSettings s = default_settings(model);
  s.max_iterations = max_iterations;
  s.expected_decrease_tolerance = tolerance;
  s.relative_tolerance = 0.0;
  s.step_tolerance = 0.0;
  s.model_agreement_tolerance = 0.0;
  return s;
}

// Tick the loop for the scenario's duration. Sample i is the plant after tick i, at time
// (i + 1) dt, compared with the reference at that same time.
inline Trace run_scenario(JointLoop& loop, const Scenario& s, double x2_start) {
  loop.reset(s.initial_x1, x2_start);
  Trace tr;
  const double dt = loop.mpc().settings().dt;
  const int ticks = static_cast<int>(std::lround(s.duration / dt));
  for (int i = 0; i < ticks; ++i) {
    const double t = i * dt;
    const double ref = s.torque_ref(t);
    const double rate = s.torque_rate ? s.torque_rate(t) : 0.0;
    double ext = s.external ? s.external(t) : 0.0;
    if (s.environment) ext += s.environment(loop.plant().output().q, loop.plant().output().q_rate);
    const JointSample& out = loop.step(ref, s.stiffness_ref, ext, rate, s.output ? s.output(t) : 0.0);
    tr.time.push_back(t + dt);
    tr.reference.push_back(s.torque_ref(t + dt));
    tr.torque.push_back(out.torque);
    tr.stiffness.push_back(out.stiffness);
    tr.x1.push_back(out.spring_state[0]);
    tr.x2.push_back(out.spring_state[1]);
    tr.x1_rate.push_back(out.spring_state[2]);
    tr.x2_rate.push_back(out.spring_state[3]);
    tr.cost.push_back(out.cost);
    tr.iterations.push_back(out.iterations);
    tr.solve_us.push_back(out.solve_time_us);
    tr.faults.push_back(out.fault);
    tr.limit_violated = tr.limit_violated || out.limit_violated;
    tr.non_finite = tr.non_finite || !std::isfinite(out.torque) || !out.control.allFinite();
  }
  return tr;
}

// Rest-to-rest minimum time for a motor with acceleration and rate limits to move by d:
// the physical floor of any controller's step response (bang-bang, triangle or
// trapezoid profile).
inline double min_move_time(double d, double accel_max, double rate_max) {
  d = std::abs(d);
  const double t_triangle = 2.0 * std::sqrt(d / accel_max);
  if (0.5 * t_triangle * accel_max <= rate_max) return t_triangle;
  return d / rate_max + rate_max / accel_max;
}

}  // namespace sotvsa::vsa::test
