// TrackingRecord against the brute-force record (every sample kept, the batch functions of
// tracking_metrics.hpp) on random runs: every answer it gives is bit-identical, and it
// refuses exactly the questions whose answer needs a sample it no longer keeps.
#include <gtest/gtest.h>

#include "vsa/math/tracking_record.hpp"

#include <cmath>
#include <random>
#include <string>

namespace sotvsa::vsa {
namespace {

constexpr double kDt = 1e-4;

// A run recorded both ways.
struct RecordedRun {
  std::vector<double> time, reference, output, solve_us;
  std::vector<int> iterations;
  std::vector<bool> faults;
  TrackingRecord record;
  explicit RecordedRun(std::size_t window) : record(window) {}

  void add(double t, double r, double o, int it, double us, bool f) {
    time.push_back(t);
    reference.push_back(r);
    output.push_back(o);
    iterations.push_back(it);
    solve_us.push_back(us);
    faults.push_back(f);
    record.add(t, r, o, it, us, f);
  }
  // Samples [0, forgotten) are the ones the record no longer keeps.
  std::size_t forgotten() const { return static_cast<std::size_t>(record.forgotten()); }
};

// A torque reference with steps and an output lagging it with noise, as a run gives.
void record_random_run(RecordedRun& run, std::mt19937& rng, std::size_t samples) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.05);
  const long first_tick = std::uniform_int_distribution<long>(0, 20000)(rng);
  double reference = 0.0, output = 0.0;
  for (std::size_t k = 0; k < samples; ++k) {
    if (unit(rng) < 0.005) reference = std::uniform_real_distribution<double>(-10.0, 10.0)(rng);
    output += 0.05 * (reference - output) + noise(rng);
    run.add(static_cast<double>(first_tick + static_cast<long>(k)) * kDt, reference, output,
            std::uniform_int_distribution<int>(0, 6)(rng), 20.0 + 30.0 * unit(rng), unit(rng) < 0.002);
  }
}

// A time near the run's: before it, inside (on a sample or between), after it.
double random_time(const RecordedRun& run, std::mt19937& rng) {
  const double t0 = run.time.front(), t1 = run.time.back();
  const double u = std::uniform_real_distribution<double>(-0.1, 1.1)(rng);
  const double t = t0 + u * (t1 - t0);
  if (std::uniform_int_distribution<int>(0, 1)(rng) == 0) return t;
  return run.time[std::uniform_int_distribution<std::size_t>(0, run.time.size() - 1)(rng)];
}

// The independent rule: a window's answer needs a forgotten sample iff the window holds
// one and does not hold every sample (then the running totals cannot give it either).
bool errors_need_a_forgotten_sample(const RecordedRun& run, double t0, double t1) {
  bool holds_forgotten = false, holds_all = true;
  for (std::size_t i = 0; i < run.time.size(); ++i) {
    const bool in = run.time[i] >= t0 && run.time[i] <= t1;
    if (in && i < run.forgotten()) holds_forgotten = true;
    if (!in) holds_all = false;
  }
  return holds_forgotten && !holds_all;
}

// recovery_time() walks back from the end to the last sample outside the band (stopping
// before t_event): it needs a forgotten sample iff every kept sample it walks over is
// inside the band and the walk goes on into the forgotten ones.
bool recovery_needs_a_forgotten_sample(const RecordedRun& run, double t_event, double band) {
  for (std::size_t i = run.time.size(); i-- > run.forgotten();) {
    if (run.time[i] < t_event) return false;
    if (std::abs(run.output[i] - run.reference[i]) > band) return false;
  }
  return run.forgotten() > 0 && run.time[run.forgotten() - 1] >= t_event;
}

void expect_same_steps(const std::vector<StepMetrics>& a, const std::vector<StepMetrics>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].time, b[i].time);
    EXPECT_EQ(a[i].from, b[i].from);
    EXPECT_EQ(a[i].to, b[i].to);
    EXPECT_EQ(a[i].rise_time, b[i].rise_time);
    EXPECT_EQ(a[i].overshoot, b[i].overshoot);
    EXPECT_EQ(a[i].settle_error, b[i].settle_error);
  }
}

TEST(TrackingRecord, AnswersBitForBitAsEverySampleKeptOrRefusesWhenItNeedsAForgottenOne) {
  std::mt19937 rng(20261223);
  int from_totals = 0, from_kept = 0, refused_errors = 0, recoveries = 0, refused_recoveries = 0, refused_steps = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const std::size_t samples = std::uniform_int_distribution<std::size_t>(1, 4000)(rng);
    const std::size_t window = std::uniform_int_distribution<std::size_t>(1, samples * 3 / 2 + 1)(rng);
    RecordedRun run(window);
    record_random_run(run, rng, samples);
    ASSERT_EQ(run.record.samples(), static_cast<std::int64_t>(samples));
    ASSERT_EQ(run.record.kept(), std::min(samples, window));

    for (int q = 0; q < 40; ++q) {
      double t0 = random_time(run, rng), t1 = random_time(run, rng);
      if (q % 4 == 0) t0 = run.time.front() - 1.0, t1 = run.time.back() + 1.0;  // the whole run
      const bool needs_forgotten = errors_need_a_forgotten_sample(run, t0, t1);
      try {
        const ErrorMetrics got = run.record.errors(t0, t1);
        const ErrorMetrics want = error_metrics(run.time, run.reference, run.output, t0, t1);
        EXPECT_FALSE(needs_forgotten) << "answered a window that holds forgotten samples";
        EXPECT_EQ(got.rms, want.rms) << "errors(" << t0 << ", " << t1 << ") trial " << trial;
        EXPECT_EQ(got.peak, want.peak) << "errors(" << t0 << ", " << t1 << ") trial " << trial;
        (t0 <= run.time.front() && t1 >= run.time.back() ? from_totals : from_kept)++;
      } catch (const OutsideRecordWindow&) {
        EXPECT_TRUE(needs_forgotten) << "refused errors(" << t0 << ", " << t1 << ") though it needs no forgotten sample";
        ++refused_errors;
      }

      const double t_event = random_time(run, rng);
      const double band = std::uniform_real_distribution<double>(0.0, 0.3)(rng);
      const bool recovery_needs = recovery_needs_a_forgotten_sample(run, t_event, band);
      try {
        const double got = run.record.recovery(t_event, band);
        EXPECT_FALSE(recovery_needs) << "answered a recovery that depends on forgotten samples";
        EXPECT_EQ(got, recovery_time(run.time, run.reference, run.output, t_event, band));
        ++recoveries;
      } catch (const OutsideRecordWindow&) {
        EXPECT_TRUE(recovery_needs) << "refused recovery(" << t_event << ", " << band << ")";
        ++refused_recoveries;
      }
    }

    try {
      const auto got = run.record.steps(1.0);
      EXPECT_EQ(run.forgotten(), 0u) << "answered steps() with forgotten samples";
      expect_same_steps(got, step_metrics(run.time, run.reference, run.output, 1.0));
    } catch (const OutsideRecordWindow&) {
      EXPECT_GT(run.forgotten(), 0u) << "refused steps() with every sample kept";
      ++refused_steps;
    }

    const SolverMetrics got = run.record.solver(), want = solver_metrics(run.iterations, run.solve_us, run.faults);
    EXPECT_EQ(got.mean_iterations, want.mean_iterations);
    EXPECT_EQ(got.max_iterations, want.max_iterations);
    EXPECT_EQ(got.mean_solve_us, want.mean_solve_us);
    EXPECT_EQ(got.max_solve_us, want.max_solve_us);
    EXPECT_EQ(got.faults, want.faults);
    EXPECT_TRUE(std::isnan(got.median_solve_us));  // a median needs every sample
  }
  // Every path was taken, many times.
  std::printf("[measured] errors: %d from the totals, %d from the kept samples, %d refused; recovery: %d answered, "
              "%d refused; steps: %d refused of 300\n",
              from_totals, from_kept, refused_errors, recoveries, refused_recoveries, refused_steps);
  EXPECT_GT(from_totals, 1000);
  EXPECT_GT(from_kept, 1000);
  EXPECT_GT(refused_errors, 500);
  EXPECT_GT(refused_recoveries, 50);
  EXPECT_GT(refused_steps, 50);
  EXPECT_LT(refused_steps, 250);
}

TEST(TrackingRecord, ARefusalNamesTheWindowKeptAndWhatToDo) {
  RecordedRun run(100);
  std::mt19937 rng(1);
  record_random_run(run, rng, 1000);
  try {
    run.record.errors(run.time[10], run.time[500]);
    FAIL() << "errors over forgotten samples answered";
  } catch (const OutsideRecordWindow& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("keeps only its last 100 samples"), std::string::npos) << what;
    EXPECT_NE(what.find("900 older ones forgotten, of 1000 recorded"), std::string::npos) << what;
    EXPECT_NE(what.find("keep more samples before the run"), std::string::npos) << what;
  }
}

TEST(TrackingRecord, ResizingKeepsTheNewestSamplesAndStaysExact) {
  std::mt19937 rng(7);
  RecordedRun run(500);
  record_random_run(run, rng, 800);  // the ring has wrapped
  run.record.set_window(200);        // keeps the newest 200
  EXPECT_EQ(run.record.kept(), 200u);
  EXPECT_EQ(run.record.forgotten(), 600);
  EXPECT_EQ(run.record.oldest_kept_time(), run.time[600]);
  run.record.set_window(1000);  // room again; what was forgotten stays forgotten
  for (int k = 0; k < 300; ++k) run.add(run.time.back() + kDt, 1.0, 0.9 + 0.001 * k, 1, 20.0, false);
  EXPECT_EQ(run.record.kept(), 500u);
  const double t0 = run.time[600], t1 = run.time.back();
  const ErrorMetrics got = run.record.errors(t0, t1), want = error_metrics(run.time, run.reference, run.output, t0, t1);
  EXPECT_EQ(got.rms, want.rms);
  EXPECT_EQ(got.peak, want.peak);
  EXPECT_THROW(run.record.errors(run.time[599], t1), OutsideRecordWindow);
  const ErrorMetrics all = run.record.errors(0.0, 1e9);
  EXPECT_EQ(all.rms, error_metrics(run.time, run.reference, run.output, 0.0, 1e9).rms);
}

TEST(TrackingRecord, ClearForgetsTheRunAndStartsAnew) {
  std::mt19937 rng(3);
  RecordedRun run(50);
  record_random_run(run, rng, 200);
  run.record.clear();
  EXPECT_EQ(run.record.samples(), 0);
  EXPECT_EQ(run.record.forgotten(), 0);
  EXPECT_EQ(run.record.errors(0.0, 1e9).rms, 0.0);
  EXPECT_EQ(run.record.solver().faults, 0);
  RecordedRun fresh(50);
  record_random_run(fresh, rng, 30);
  for (std::size_t i = 0; i < fresh.time.size(); ++i)
    run.record.add(fresh.time[i], fresh.reference[i], fresh.output[i], fresh.iterations[i], fresh.solve_us[i],
                   fresh.faults[i]);
  expect_same_steps(run.record.steps(1.0), step_metrics(fresh.time, fresh.reference, fresh.output, 1.0));
  EXPECT_EQ(run.record.errors(fresh.time[5], fresh.time[20]).rms,
            error_metrics(fresh.time, fresh.reference, fresh.output, fresh.time[5], fresh.time[20]).rms);
}

}  // namespace
}  // namespace sotvsa::vsa
