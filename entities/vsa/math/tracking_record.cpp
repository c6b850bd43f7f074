#include "vsa/math/tracking_record.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace sotvsa::vsa {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

TrackingRecord::TrackingRecord(std::size_t window) { set_window(window); }

void TrackingRecord::set_window(std::size_t samples) {
  if (samples < 1) throw std::invalid_argument("TrackingRecord: the window must keep at least 1 sample");
  if (samples == window()) return;
  std::vector<double> time, reference, output;
  kept_series(time, reference, output);
  const std::size_t retained = std::min(kept_, samples);
  const std::size_t skipped = kept_ - retained;
  if (skipped > 0) last_forgotten_time_ = time[skipped - 1];
  // Written through, not only reserved: every page of the ring is faulted in here, so the
  // first lap of add() takes no page fault (a reserved vector's pages fault as it fills).
  time_.assign(samples, kNaN);
  reference_.assign(samples, kNaN);
  output_.assign(samples, kNaN);
  std::copy(time.begin() + static_cast<std::ptrdiff_t>(skipped), time.end(), time_.begin());
  std::copy(reference.begin() + static_cast<std::ptrdiff_t>(skipped), reference.end(), reference_.begin());
  std::copy(output.begin() + static_cast<std::ptrdiff_t>(skipped), output.end(), output_.begin());
  kept_ = retained;
  next_ = retained % samples;
}

void TrackingRecord::add(double time, double reference, double output, int iterations, double solve_us,
                         bool fault) noexcept {
  if (count_ == 0) first_time_ = time;
  last_time_ = time;
  ++count_;
  // The same operations, in the same order, as error_metrics() and solver_metrics().
  const double e = output - reference;
  squared_error_sum_ += e * e;
  peak_error_ = std::max(peak_error_, std::abs(e));
  iteration_sum_ += iterations;
  max_iterations_ = std::max(max_iterations_, iterations);
  solve_us_sum_ += solve_us;
  max_solve_us_ = std::max(max_solve_us_, solve_us);
  if (fault) ++faults_;

  if (kept_ == window()) last_forgotten_time_ = time_[next_];  // overwriting the oldest
  else ++kept_;
  time_[next_] = time;
  reference_[next_] = reference;
  output_[next_] = output;
  next_ = next_ + 1 == window() ? 0 : next_ + 1;
}

void TrackingRecord::clear() noexcept {
  next_ = kept_ = 0;
  count_ = 0;
  first_time_ = last_time_ = last_forgotten_time_ = 0.0;
  squared_error_sum_ = peak_error_ = 0.0;
  iteration_sum_ = solve_us_sum_ = max_solve_us_ = 0.0;
  max_iterations_ = faults_ = 0;
}

double TrackingRecord::oldest_kept_time() const { return kept_ > 0 ? time_[kept_index(0)] : kNaN; }

std::size_t TrackingRecord::kept_index(std::size_t i) const {
  const std::size_t n = window();
  return (next_ + n - kept_ + i) % n;
}

void TrackingRecord::kept_series(std::vector<double>& time, std::vector<double>& reference,
                                 std::vector<double>& output) const {
  time.resize(kept_);
  reference.resize(kept_);
  output.resize(kept_);
  for (std::size_t i = 0; i < kept_; ++i) {
    const std::size_t k = kept_index(i);
    time[i] = time_[k];
    reference[i] = reference_[k];
    output[i] = output_[k];
  }
}

void TrackingRecord::refuse(const std::string& query, const std::string& needs) const {
  std::ostringstream m;
  m << query << " needs " << needs << ", but the record keeps only its last " << window() << " samples (" << kept_
    << " kept, from " << oldest_kept_time() << " to " << last_time_ << " s; " << forgotten()
    << " older ones forgotten, of " << count_ << " recorded since " << first_time_
    << " s): ask about the kept samples or the whole run, or keep more samples before the run";
  throw OutsideRecordWindow(m.str());
}

ErrorMetrics TrackingRecord::errors(double t0, double t1) const {
  if (count_ == 0) return {};
  if (t0 <= first_time_ && t1 >= last_time_) {
    ErrorMetrics m;
    m.rms = std::sqrt(squared_error_sum_ / static_cast<double>(count_));
    m.peak = peak_error_;
    return m;
  }
  // Forgotten samples are those with times in [first_time_, last_forgotten_time_]; an
  // empty window (t0 > t1) holds none.
  if (forgotten() == 0 || t0 > t1 || t1 < first_time_ || t0 > last_forgotten_time_) {
    std::vector<double> time, reference, output;
    kept_series(time, reference, output);
    return error_metrics(time, reference, output, t0, t1);
  }
  std::ostringstream q, needs;
  q << "errors(" << t0 << ", " << t1 << " s)";
  needs << "the samples from " << std::max(t0, first_time_) << " s";
  refuse(q.str(), needs.str());
}

std::vector<StepMetrics> TrackingRecord::steps(double step_threshold) const {
  if (forgotten() > 0) {
    std::ostringstream q;
    q << "steps(" << step_threshold << ")";
    refuse(q.str(), "every sample of the run (a step's settle error is over the last 20 % of its segment)");
  }
  std::vector<double> time, reference, output;
  kept_series(time, reference, output);
  return step_metrics(time, reference, output, step_threshold);
}

double TrackingRecord::recovery(double t_event, double band) const {
  // recovery_time()'s walk back from the end, over the kept samples.
  for (std::size_t i = kept_; i-- > 0;) {
    const std::size_t k = kept_index(i);
    if (time_[k] < t_event) return 0.0;  // never left the band after t_event
    if (std::abs(output_[k] - reference_[k]) > band) {
      if (i + 1 == kept_) return -1.0;  // still outside at the end
      return time_[kept_index(i + 1)] - t_event;
    }
  }
  if (forgotten() == 0 || t_event > last_forgotten_time_) return 0.0;
  std::ostringstream q, needs;
  q << "recovery(" << t_event << " s, band " << band << ")";
  needs << "the samples from " << t_event << " s (every kept one is within the band)";
  refuse(q.str(), needs.str());
}

SolverMetrics TrackingRecord::solver() const {
  SolverMetrics m;
  if (count_ == 0) return m;
  const auto n = static_cast<double>(count_);
  m.mean_iterations = iteration_sum_ / n;
  m.max_iterations = max_iterations_;
  m.mean_solve_us = solve_us_sum_ / n;
  m.median_solve_us = kNaN;
  m.max_solve_us = max_solve_us_;
  m.faults = faults_;
  return m;
}

}  // namespace sotvsa::vsa
