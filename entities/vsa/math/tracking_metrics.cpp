#include "vsa/math/tracking_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace sotvsa::vsa {

std::vector<StepMetrics> step_metrics(const std::vector<double>& time, const std::vector<double>& reference,
                                      const std::vector<double>& output, double step_threshold) {
  std::vector<std::size_t> starts;
  for (std::size_t i = 1; i < reference.size(); ++i) {
    if (std::abs(reference[i] - reference[i - 1]) > step_threshold) starts.push_back(i);
  }
  std::vector<StepMetrics> steps;
  for (std::size_t s = 0; s < starts.size(); ++s) {
    const std::size_t begin = starts[s];
    const std::size_t end = s + 1 < starts.size() ? starts[s + 1] : reference.size();
    StepMetrics m;
    m.time = time[begin];
    m.from = reference[begin - 1];
    m.to = reference[begin];
    const double delta = m.to - m.from;
    const double sign = delta > 0 ? 1.0 : -1.0;
    const double threshold = m.from + 0.97 * delta;
    double worst = 0.0;
    for (std::size_t i = begin; i < end; ++i) {
      if (m.rise_time < 0 && sign * (output[i] - threshold) >= 0) m.rise_time = time[i] - m.time;
      worst = std::max(worst, sign * (output[i] - m.to));
    }
    m.overshoot = worst / std::abs(delta);
    const std::size_t tail = begin + (end - begin) * 4 / 5;
    double sum = 0.0;
    for (std::size_t i = tail; i < end; ++i) sum += std::abs(output[i] - reference[i]);
    m.settle_error = end > tail ? sum / static_cast<double>(end - tail) : 0.0;
    steps.push_back(m);
  }
  return steps;
}

ErrorMetrics error_metrics(const std::vector<double>& time, const std::vector<double>& reference,
                           const std::vector<double>& output, double t_begin, double t_end) {
  ErrorMetrics m;
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < time.size(); ++i) {
    if (time[i] < t_begin || time[i] > t_end) continue;
    const double e = output[i] - reference[i];
    sum += e * e;
    m.peak = std::max(m.peak, std::abs(e));
    ++n;
  }
  m.rms = n > 0 ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
  return m;
}

double recovery_time(const std::vector<double>& time, const std::vector<double>& reference,
                     const std::vector<double>& output, double t_event, double band) {
  // Walk back from the end to the last sample outside the band.
  std::size_t last_out = time.size();
  for (std::size_t i = time.size(); i-- > 0;) {
    if (time[i] < t_event) break;
    if (std::abs(output[i] - reference[i]) > band) {
      last_out = i;
      break;
    }
  }
  if (last_out == time.size()) return 0.0;     // never left the band
  if (last_out + 1 >= time.size()) return -1.0; // still outside at the end
  return time[last_out + 1] - t_event;
}

SolverMetrics solver_metrics(const std::vector<int>& iterations, const std::vector<double>& solve_us,
                             const std::vector<bool>& faults) {
  SolverMetrics m;
  if (iterations.empty()) return m;
  double it_sum = 0.0, us_sum = 0.0;
  for (std::size_t i = 0; i < iterations.size(); ++i) {
    it_sum += iterations[i];
    m.max_iterations = std::max(m.max_iterations, iterations[i]);
    us_sum += solve_us[i];
    m.max_solve_us = std::max(m.max_solve_us, solve_us[i]);
    if (faults[i]) ++m.faults;
  }
  m.mean_iterations = it_sum / static_cast<double>(iterations.size());
  m.mean_solve_us = us_sum / static_cast<double>(iterations.size());
  std::vector<double> sorted = solve_us;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  m.median_solve_us = sorted[sorted.size() / 2];
  return m;
}

}  // namespace sotvsa::vsa
