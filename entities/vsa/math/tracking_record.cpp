#include "vsa/math/tracking_record.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace sotvsa::vsa {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

TrackingRecord::TrackingRecord(std::size_t window, std::size_t channels) {
  if (channels < 1) throw std::invalid_argument("TrackingRecord: at least 1 channel");
  if (window < 1) throw std::invalid_argument("TrackingRecord: the window must keep at least 1 sample");
  channels_ = channels;
  totals_.assign(channels, ChannelTotals{});
  allocate(window, channels);
}

// A ring of `samples` slots of `channels`, written through, not only reserved: every page
// is faulted in here, so the first lap of add() takes no page fault (a reserved vector's
// pages fault as it fills). Keeps the newest kept samples that fit (channels unchanged).
void TrackingRecord::allocate(std::size_t samples, std::size_t channels) {
  std::vector<double> time(samples, kNaN), reference(samples * channels, kNaN), output(samples * channels, kNaN);
  const bool keep = channels == channels_ && !time_.empty();
  const std::size_t retained = keep ? std::min(kept_, samples) : 0;
  if (keep) {
    const std::size_t skipped = kept_ - retained;
    if (skipped > 0) last_forgotten_time_ = time_[kept_index(skipped - 1)];
    for (std::size_t i = 0; i < retained; ++i) {
      const std::size_t from = kept_index(skipped + i);
      time[i] = time_[from];
      std::copy_n(reference_.begin() + static_cast<std::ptrdiff_t>(from * channels), channels,
                  reference.begin() + static_cast<std::ptrdiff_t>(i * channels));
      std::copy_n(output_.begin() + static_cast<std::ptrdiff_t>(from * channels), channels,
                  output.begin() + static_cast<std::ptrdiff_t>(i * channels));
    }
  }
  time_.swap(time);
  reference_.swap(reference);
  output_.swap(output);
  kept_ = retained;
  next_ = retained % samples;
}

void TrackingRecord::set_window(std::size_t samples) {
  if (samples < 1) throw std::invalid_argument("TrackingRecord: the window must keep at least 1 sample");
  if (samples == window()) return;
  allocate(samples, channels_);
}

void TrackingRecord::set_channels(std::size_t n) {
  if (n < 1) throw std::invalid_argument("TrackingRecord: at least 1 channel");
  if (n == channels_) return;
  clear();
  channels_ = n;  // allocate() keeps nothing: no sample is kept after clear()
  totals_.assign(n, ChannelTotals{});
  allocate(window(), n);
}

void TrackingRecord::add(double time, double reference, double output, int iterations, double solve_us,
                         bool fault) noexcept {
  const double it = iterations, f = fault ? 1.0 : 0.0;
  add(time, &reference, &output, &it, solve_us, &f);
}

void TrackingRecord::add(double time, const double* reference, const double* output, const double* iterations,
                         double solve_us, const double* faults) noexcept {
  if (count_ == 0) first_time_ = time;
  last_time_ = time;
  ++count_;
  // The same operations, in the same order, as error_metrics() and solver_metrics(), per
  // channel.
  solve_us_sum_ += solve_us;
  max_solve_us_ = std::max(max_solve_us_, solve_us);
  if (kept_ == window()) last_forgotten_time_ = time_[next_];  // overwriting the oldest
  else ++kept_;
  time_[next_] = time;
  double* ref = reference_.data() + next_ * channels_;
  double* out = output_.data() + next_ * channels_;
  for (std::size_t c = 0; c < channels_; ++c) {
    ChannelTotals& s = totals_[c];
    const double e = output[c] - reference[c];
    s.squared_error_sum += e * e;
    s.peak_error = std::max(s.peak_error, std::abs(e));
    const int it = iterations ? static_cast<int>(iterations[c]) : 0;
    s.iteration_sum += it;
    s.max_iterations = std::max(s.max_iterations, it);
    if (faults && faults[c] != 0.0) ++s.faults;
    ref[c] = reference[c];
    out[c] = output[c];
  }
  next_ = next_ + 1 == window() ? 0 : next_ + 1;
}

void TrackingRecord::clear() noexcept {
  next_ = kept_ = 0;
  count_ = 0;
  first_time_ = last_time_ = last_forgotten_time_ = 0.0;
  solve_us_sum_ = max_solve_us_ = 0.0;
  for (ChannelTotals& s : totals_) s = ChannelTotals{};
}

double TrackingRecord::oldest_kept_time() const { return kept_ > 0 ? time_[kept_index(0)] : kNaN; }

std::size_t TrackingRecord::kept_index(std::size_t i) const {
  const std::size_t n = window();
  return (next_ + n - kept_ + i) % n;
}

void TrackingRecord::check_channel(std::size_t channel) const {
  if (channel >= channels_) {
    std::ostringstream m;
    m << "TrackingRecord: no channel " << channel << " (the record has " << channels_ << ")";
    throw std::out_of_range(m.str());
  }
}

void TrackingRecord::kept_series(std::size_t channel, std::vector<double>& time, std::vector<double>& reference,
                                 std::vector<double>& output) const {
  time.resize(kept_);
  reference.resize(kept_);
  output.resize(kept_);
  for (std::size_t i = 0; i < kept_; ++i) {
    const std::size_t k = kept_index(i);
    time[i] = time_[k];
    reference[i] = reference_[k * channels_ + channel];
    output[i] = output_[k * channels_ + channel];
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

ErrorMetrics TrackingRecord::errors(std::size_t channel, double t0, double t1) const {
  check_channel(channel);
  if (count_ == 0) return {};
  if (t0 <= first_time_ && t1 >= last_time_) {
    const ChannelTotals& s = totals_[channel];
    ErrorMetrics m;
    m.rms = std::sqrt(s.squared_error_sum / static_cast<double>(count_));
    m.peak = s.peak_error;
    return m;
  }
  // Forgotten samples are those with times in [first_time_, last_forgotten_time_]; an
  // empty window (t0 > t1) holds none.
  if (forgotten() == 0 || t0 > t1 || t1 < first_time_ || t0 > last_forgotten_time_) {
    std::vector<double> time, reference, output;
    kept_series(channel, time, reference, output);
    return error_metrics(time, reference, output, t0, t1);
  }
  std::ostringstream q, needs;
  q << "errors(" << t0 << ", " << t1 << " s)";
  needs << "the samples from " << std::max(t0, first_time_) << " s";
  refuse(q.str(), needs.str());
}

std::vector<StepMetrics> TrackingRecord::steps(std::size_t channel, double step_threshold) const {
  check_channel(channel);
  if (forgotten() > 0) {
    std::ostringstream q;
    q << "steps(" << step_threshold << ")";
    refuse(q.str(), "every sample of the run (a step's settle error is over the last 20 % of its segment)");
  }
  std::vector<double> time, reference, output;
  kept_series(channel, time, reference, output);
  return step_metrics(time, reference, output, step_threshold);
}

double TrackingRecord::recovery(std::size_t channel, double t_event, double band) const {
  check_channel(channel);
  // recovery_time()'s walk back from the end, over the kept samples.
  for (std::size_t i = kept_; i-- > 0;) {
    const std::size_t k = kept_index(i);
    if (time_[k] < t_event) return 0.0;  // never left the band after t_event
    if (std::abs(output_[k * channels_ + channel] - reference_[k * channels_ + channel]) > band) {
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

SolverMetrics TrackingRecord::solver(std::size_t channel) const {
  check_channel(channel);
  SolverMetrics m;
  if (count_ == 0) return m;
  const ChannelTotals& s = totals_[channel];
  const auto n = static_cast<double>(count_);
  m.mean_iterations = s.iteration_sum / n;
  m.max_iterations = s.max_iterations;
  m.mean_solve_us = solve_us_sum_ / n;
  m.median_solve_us = kNaN;
  m.max_solve_us = max_solve_us_;
  m.faults = s.faults;
  return m;
}

}  // namespace sotvsa::vsa
