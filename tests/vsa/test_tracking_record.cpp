// TrackingRecord against the brute-force record (every sample kept, the batch functions of
// tracking_metrics.hpp) on random runs: every answer it gives is bit-identical, and it
// refuses exactly the questions whose answer needs a sample it no longer keeps. A record of
// several channels (TorqueMetricsBank's) answers for each channel what a one-channel record
// of that channel's samples answers, bit for bit, refusals included; and, exhaustively on
// small runs, what the statistics computed here from the samples give.
#include <gtest/gtest.h>

#include "vsa/math/tracking_record.hpp"

#include <cmath>
#include <optional>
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

// The answer of a query, or that it was refused (a refusal must match a refusal).
template <class Query>
auto answer_or_refusal(Query&& query) -> std::optional<decltype(query())> {
  try {
    return query();
  } catch (const OutsideRecordWindow&) {
    return std::nullopt;
  }
}

TEST(TrackingRecord, EachChannelAnswersAsAOneChannelRecordOfItsSamples) {
  std::mt19937 rng(14);
  constexpr std::size_t kChannels = 5;
  int compared = 0, refused = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const std::size_t samples = std::uniform_int_distribution<std::size_t>(1, 3000)(rng);
    const std::size_t window = std::uniform_int_distribution<std::size_t>(1, samples * 3 / 2 + 1)(rng);
    // kChannels independent runs at the same ticks, recorded one per record and together.
    std::vector<RecordedRun> runs;
    for (std::size_t c = 0; c < kChannels; ++c) runs.emplace_back(window);
    const long first_tick = std::uniform_int_distribution<long>(0, 20000)(rng);
    std::vector<double> reference(kChannels, 0.0), output(kChannels, 0.0);
    std::vector<double> r(kChannels), o(kChannels), it(kChannels), f(kChannels);
    TrackingRecord bank(window, kChannels);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::normal_distribution<double> noise(0.0, 0.05);
    for (std::size_t k = 0; k < samples; ++k) {
      const double t = static_cast<double>(first_tick + static_cast<long>(k)) * kDt;
      const double us = 20.0 + 30.0 * unit(rng);
      for (std::size_t c = 0; c < kChannels; ++c) {
        if (unit(rng) < 0.005) reference[c] = std::uniform_real_distribution<double>(-10.0, 10.0)(rng);
        output[c] += 0.05 * (reference[c] - output[c]) + noise(rng);
        const int iterations = std::uniform_int_distribution<int>(0, 6)(rng);
        const bool fault = unit(rng) < 0.01;
        runs[c].add(t, reference[c], output[c], iterations, us, fault);
        r[c] = reference[c], o[c] = output[c], it[c] = iterations, f[c] = fault ? 1.0 : 0.0;
      }
      bank.add(t, r.data(), o.data(), it.data(), us, f.data());
    }
    ASSERT_EQ(bank.samples(), static_cast<std::int64_t>(samples));
    ASSERT_EQ(bank.kept(), runs[0].record.kept());
    EXPECT_EQ(bank.oldest_kept_time(), runs[0].record.oldest_kept_time());
    for (std::size_t c = 0; c < kChannels; ++c) {
      const TrackingRecord& one = runs[c].record;
      for (int q = 0; q < 30; ++q) {
        double t0 = random_time(runs[c], rng), t1 = random_time(runs[c], rng);
        if (q % 5 == 0) t0 = runs[c].time.front() - 1.0, t1 = runs[c].time.back() + 1.0;
        const auto got = answer_or_refusal([&] { return bank.errors(c, t0, t1); });
        const auto want = answer_or_refusal([&] { return one.errors(t0, t1); });
        ASSERT_EQ(got.has_value(), want.has_value()) << "errors(" << t0 << ", " << t1 << ") channel " << c;
        if (got) {
          EXPECT_EQ(got->rms, want->rms);
          EXPECT_EQ(got->peak, want->peak);
          ++compared;
        } else {
          ++refused;
        }
        const double t_event = random_time(runs[c], rng), band = 0.3 * unit(rng);
        const auto rec_got = answer_or_refusal([&] { return bank.recovery(c, t_event, band); });
        const auto rec_want = answer_or_refusal([&] { return one.recovery(t_event, band); });
        ASSERT_EQ(rec_got.has_value(), rec_want.has_value());
        if (rec_got) {
          EXPECT_EQ(*rec_got, *rec_want);
        }
      }
      const auto steps_got = answer_or_refusal([&] { return bank.steps(c, 1.0); });
      const auto steps_want = answer_or_refusal([&] { return one.steps(1.0); });
      ASSERT_EQ(steps_got.has_value(), steps_want.has_value());
      if (steps_got) expect_same_steps(*steps_got, *steps_want);
      const SolverMetrics a = bank.solver(c), b = one.solver();
      EXPECT_EQ(a.mean_iterations, b.mean_iterations);
      EXPECT_EQ(a.max_iterations, b.max_iterations);
      EXPECT_EQ(a.mean_solve_us, b.mean_solve_us);
      EXPECT_EQ(a.max_solve_us, b.max_solve_us);
      EXPECT_EQ(a.faults, b.faults);
    }
    // Resized, it keeps the same newest samples as the one-channel records do.
    const std::size_t smaller = std::max<std::size_t>(1, window / 2);
    bank.set_window(smaller);
    for (auto& run : runs) run.record.set_window(smaller);
    for (std::size_t c = 0; c < kChannels; ++c) {
      const double t0 = runs[c].record.oldest_kept_time(), t1 = runs[c].time.back();
      const auto got = answer_or_refusal([&] { return bank.errors(c, t0, t1); });
      const auto want = answer_or_refusal([&] { return runs[c].record.errors(t0, t1); });
      ASSERT_EQ(got.has_value(), want.has_value());
      if (got) {
        EXPECT_EQ(got->rms, want->rms);
      }
    }
  }
  std::printf("[measured] %d windows compared, %d refused by both\n", compared, refused);
  EXPECT_GT(compared, 2000);
  EXPECT_GT(refused, 200);
  EXPECT_THROW(TrackingRecord(10, 3).errors(3, 0.0, 1.0), std::out_of_range);
}

// Every run of up to 9 samples of 1 to 3 channels, windows of 1 to 5 samples, and every
// query window between and on the sample times, against the statistics computed here from
// the samples: RMS and peak over the window, or a refusal exactly when the window does not
// hold every sample and reaches into the span of the forgotten ones (the record keeps no
// forgotten time, so a window between two forgotten samples is refused too, though it
// holds none).
TEST(TrackingRecord, ExhaustiveSmallRunsAnswerTheSamplesStatistics) {
  int answered = 0, refused = 0;
  for (std::size_t channels = 1; channels <= 3; ++channels) {
    for (std::size_t window = 1; window <= 5; ++window) {
      for (std::size_t samples = 0; samples <= 9; ++samples) {
        TrackingRecord record(window, channels);
        std::vector<double> time;
        std::vector<std::vector<double>> ref(channels), out(channels);
        std::vector<double> r(channels), o(channels), it(channels), f(channels);
        std::vector<int> iterations_of(channels, 0), max_iterations(channels, 0), faults(channels, 0);
        for (std::size_t k = 0; k < samples; ++k) {
          time.push_back(static_cast<double>(k + 3));  // 3, 4, ... s
          for (std::size_t c = 0; c < channels; ++c) {
            // Distinct values per channel and sample, with exact squares.
            r[c] = static_cast<double>((k * 7 + c * 3) % 5) - 2.0;
            o[c] = static_cast<double>((k * 5 + c * 11) % 7) * 0.5 - 1.5;
            it[c] = static_cast<double>((k + c) % 4);
            f[c] = (k + 2 * c) % 3 == 0 ? 1.0 : 0.0;
            ref[c].push_back(r[c]);
            out[c].push_back(o[c]);
            iterations_of[c] += static_cast<int>(it[c]);
            max_iterations[c] = std::max(max_iterations[c], static_cast<int>(it[c]));
            faults[c] += f[c] != 0.0;
          }
          record.add(time.back(), r.data(), o.data(), it.data(), 10.0 + static_cast<double>(k), f.data());
        }
        const std::size_t forgotten = samples > window ? samples - window : 0;
        ASSERT_EQ(record.forgotten(), static_cast<std::int64_t>(forgotten));
        // Query bounds: every sample time and the half-way points, one before and after.
        std::vector<double> bounds;
        for (int b = 0; b <= 2 * static_cast<int>(samples) + 2; ++b) bounds.push_back(2.0 + 0.5 * b);
        for (std::size_t c = 0; c < channels; ++c) {
          for (const double t0 : bounds) {
            for (const double t1 : bounds) {
              double sum = 0.0, peak = 0.0;
              std::size_t in = 0;
              bool holds_forgotten = false;
              for (std::size_t i = 0; i < samples; ++i) {
                if (time[i] < t0 || time[i] > t1) continue;
                const double e = out[c][i] - ref[c][i];
                sum += e * e;
                peak = std::max(peak, std::abs(e));
                ++in;
                holds_forgotten = holds_forgotten || i < forgotten;
              }
              const bool reaches_forgotten = forgotten > 0 && t0 <= t1 && t1 >= time.front() && t0 <= time[forgotten - 1];
              ASSERT_TRUE(!holds_forgotten || reaches_forgotten);
              const bool refuse = reaches_forgotten && in < samples;
              const auto got = answer_or_refusal([&] { return record.errors(c, t0, t1); });
              ASSERT_EQ(got.has_value(), !refuse) << channels << " channels, window " << window << ", " << samples
                                                  << " samples, channel " << c << ", [" << t0 << ", " << t1 << "]";
              if (!got) {
                ++refused;
                continue;
              }
              ++answered;
              EXPECT_EQ(got->rms, in > 0 ? std::sqrt(sum / static_cast<double>(in)) : 0.0);
              EXPECT_EQ(got->peak, peak);
            }
          }
          const SolverMetrics s = record.solver(c);
          EXPECT_EQ(s.mean_iterations, samples > 0 ? iterations_of[c] / static_cast<double>(samples) : 0.0);
          EXPECT_EQ(s.max_iterations, max_iterations[c]);
          EXPECT_EQ(s.faults, faults[c]);
          EXPECT_EQ(s.max_solve_us, samples > 0 ? 10.0 + static_cast<double>(samples - 1) : 0.0);
        }
      }
    }
  }
  std::printf("[measured] %d small windows answered, %d refused\n", answered, refused);
  EXPECT_GT(refused, 1000);
}

}  // namespace
}  // namespace sotvsa::vsa
