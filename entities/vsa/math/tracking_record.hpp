// A torque-tracking run's record in bounded memory, for runs of any length: one channel
// (the TorqueMetrics entity, one joint) or several recorded at the same ticks (the
// TorqueMetricsBank entity, a robot's joints; a one-hour soak is 36 M samples per joint).
//
// One idea: what covers the whole run is a running total, what covers a part of it comes
// from a ring of the last `window` samples, and a question the record cannot answer exactly
// is refused. The totals (per channel: squared and peak error, solver iterations, faults;
// per sample: solve time) are summed per sample in the order the batch functions of
// tracking_metrics.hpp sum them, so a whole-run answer is bit-identical to theirs on every
// sample; a window query over kept samples runs those functions on them. A channel's
// answers do not depend on the other channels: N channels answer as N one-channel records
// fed the same samples, bit for bit. The ring keeps one time per sample and the channels'
// references and outputs side by side (a sample's values are contiguous, so add() writes
// two runs of `channels` doubles). It is allocated and written through (its pages faulted
// in) when it is sized, so add() allocates nothing and takes no page fault.
//
// Sample times must not decrease (they are ticks times dt).
#pragma once

#include "vsa/math/tracking_metrics.hpp"

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace sotvsa::vsa {

// A query that needs samples the record no longer keeps; what() names the window kept.
class OutsideRecordWindow : public std::out_of_range {
public:
  using std::out_of_range::out_of_range;
};

class TrackingRecord {
public:
  explicit TrackingRecord(std::size_t window = 1, std::size_t channels = 1);

  // Keep the last `samples` samples (>= 1). Allocates and touches the ring; keeps the
  // newest of the samples already kept that fit. Not for the real-time path.
  void set_window(std::size_t samples);
  std::size_t window() const { return time_.size(); }
  // Record `n` channels (>= 1) from now on: forgets what was recorded if n changes.
  // Allocates and touches the ring. Not for the real-time path.
  void set_channels(std::size_t n);
  std::size_t channels() const { return channels_; }

  // One sample of a one-channel record.
  void add(double time, double reference, double output, int iterations, double solve_us, bool fault) noexcept;
  // One sample of every channel: reference[c], output[c] for each of the channels();
  // iterations[c] (truncated to an int, as the one-channel add takes it) and faults[c]
  // (non-zero: a fault) may be null (0 for every channel); solve_us is the sample's.
  void add(double time, const double* reference, const double* output, const double* iterations, double solve_us,
           const double* faults) noexcept;
  void clear() noexcept;

  std::int64_t samples() const { return count_; }                 // recorded since the start or clear()
  std::int64_t forgotten() const { return count_ - static_cast<std::int64_t>(kept_); }  // not kept any more
  std::size_t kept() const { return kept_; }
  double first_time() const { return first_time_; }               // of the first sample recorded
  double last_time() const { return last_time_; }                 // of the newest
  double oldest_kept_time() const;                                // NaN if nothing is kept

  // Channel `channel`'s figures (the forms without it: channel 0).
  // As error_metrics() on every sample recorded: exact when [t0, t1] holds every sample or
  // only kept ones; otherwise throws OutsideRecordWindow.
  ErrorMetrics errors(std::size_t channel, double t0, double t1) const;
  ErrorMetrics errors(double t0, double t1) const { return errors(0, t0, t1); }
  // As step_metrics() on every sample: needs every sample kept (a segment's settle error is
  // over its last 20 %, known only at its end); otherwise throws.
  std::vector<StepMetrics> steps(std::size_t channel, double step_threshold) const;
  std::vector<StepMetrics> steps(double step_threshold) const { return steps(0, step_threshold); }
  // As recovery_time() on every sample: exact when the last sample outside the band, or
  // t_event, is within the kept samples (or nothing was forgotten); otherwise throws.
  double recovery(std::size_t channel, double t_event, double band) const;
  double recovery(double t_event, double band) const { return recovery(0, t_event, band); }
  // As solver_metrics() on every sample, from the totals; median_solve_us is NaN (a median
  // needs every sample), 0 when nothing was recorded, as solver_metrics() gives.
  SolverMetrics solver(std::size_t channel) const;
  SolverMetrics solver() const { return solver(0); }

private:
  struct ChannelTotals {
    double squared_error_sum = 0.0, peak_error = 0.0, iteration_sum = 0.0;
    int max_iterations = 0, faults = 0;
  };
  std::size_t kept_index(std::size_t i) const;  // ring slot of the i-th oldest kept sample
  void kept_series(std::size_t channel, std::vector<double>& time, std::vector<double>& reference,
                   std::vector<double>& output) const;
  void check_channel(std::size_t channel) const;
  void allocate(std::size_t samples, std::size_t channels);
  [[noreturn]] void refuse(const std::string& query, const std::string& needs) const;

  std::size_t channels_ = 1;
  // The ring: the last kept_ samples end at slot next_ - 1 (mod window); slot s holds the
  // time time_[s] and channel c's values at reference_[s * channels_ + c], output_[...].
  std::vector<double> time_, reference_, output_;
  std::size_t next_ = 0, kept_ = 0;
  // Whole-run totals.
  std::int64_t count_ = 0;
  double first_time_ = 0.0, last_time_ = 0.0;
  double last_forgotten_time_ = 0.0;  // of the newest sample no longer kept (if any)
  double solve_us_sum_ = 0.0, max_solve_us_ = 0.0;
  std::vector<ChannelTotals> totals_;
};

}  // namespace sotvsa::vsa
