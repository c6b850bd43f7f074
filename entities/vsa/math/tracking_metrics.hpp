// Figures of merit of a recorded torque-tracking run, as the paper's §V-A discusses them:
// rise time to 97 % of each reference step, overshoot, RMS and peak error, recovery time
// after a disturbance, and the solver's iterations and time per tick.
//
// One idea: metrics are computed after the run from plain recorded series (time,
// reference, output), so the same code serves the C++ tests and the Lua scenarios (which
// record traces through the graph); nothing here is on the real-time path.
#pragma once

#include <vector>

namespace sotvsa::vsa {

struct StepMetrics {
  double time = 0.0;         // when the reference stepped [s]
  double from = 0.0, to = 0.0;
  double rise_time = -1.0;   // to 97 % of the step; -1: never within the segment [s]
  double overshoot = 0.0;    // max excursion past `to`, as a fraction of |to - from|
  double settle_error = 0.0; // |error| averaged over the last 20 % of the segment [N m]
};

struct ErrorMetrics {
  double rms = 0.0;
  double peak = 0.0;
};

struct SolverMetrics {
  double mean_iterations = 0.0;
  int max_iterations = 0;
  double mean_solve_us = 0.0;
  double median_solve_us = 0.0;  // robust to the odd tick the OS preempts
  double max_solve_us = 0.0;
  int faults = 0;
};

// Reference steps are the samples where |ref[i] - ref[i-1]| > step_threshold; each step's
// segment runs to the next step or the end.
std::vector<StepMetrics> step_metrics(const std::vector<double>& time, const std::vector<double>& reference,
                                      const std::vector<double>& output, double step_threshold);

// RMS and peak |output - reference| over samples with time in [t_begin, t_end].
ErrorMetrics error_metrics(const std::vector<double>& time, const std::vector<double>& reference,
                           const std::vector<double>& output, double t_begin, double t_end);

// Time after t_event until |output - reference| stays within `band` to the end of the
// record; -1 if it never does.
double recovery_time(const std::vector<double>& time, const std::vector<double>& reference,
                     const std::vector<double>& output, double t_event, double band);

SolverMetrics solver_metrics(const std::vector<int>& iterations, const std::vector<double>& solve_us,
                             const std::vector<bool>& faults);

}  // namespace sotvsa::vsa
