// The TorqueMetrics entity: its answers are the batch metrics of the series it read (every
// sample kept, independently recorded here), a question outside the samples it keeps is an
// error that says which and what to set, and a steady tick neither allocates nor takes a
// page fault (its ring is written through when sized, not filled page by page).
#include <gtest/gtest.h>

#include "vsa/math/tracking_metrics.hpp"

#include "sotvsa/kernel/error.hpp"
#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include "allocation_counter.hpp"

#include <sys/resource.h>

#include <string>

namespace sotvsa::vsa {
namespace {

using Eigen::VectorXd;

// Minor page faults of the calling thread so far.
long minor_faults_of_this_thread() {
  rusage usage{};
  getrusage(RUSAGE_THREAD, &usage);
  return usage.ru_minflt;
}

// A reference Sine and an output Sine (another frequency) into a TorqueMetrics.
struct MetricsGraph {
  Graph g;
  Entity* metrics;
  explicit MetricsGraph(std::int64_t capacity) {
    PluginLoader::instance().load("std");
    PluginLoader::instance().load("vsa");
    auto sine = [&](const char* name, double amplitude, double frequency) {
      auto& s = g.create("Sine", name);
      s.set_parameter("amplitude", Value(amplitude));
      s.set_parameter("frequency", Value(frequency));
    };
    sine("ref", 10.0, 3.0);
    sine("out", 9.0, 3.1);
    metrics = &g.create("TorqueMetrics", "metrics");
    metrics->set_parameter("capacity", Value(capacity));
    g.plug("ref.out", "metrics.ref");
    g.plug("out.out", "metrics.out");
  }
  VectorXd call(const std::string& command, std::vector<Value> args = {}) {
    const auto v = metrics->call(command, args);
    if (const auto* d = std::get_if<double>(&*v)) return VectorXd::Constant(1, *d);
    return std::get<VectorXd>(*v);
  }
};

TEST(TorqueMetricsEntity, AnswersAsEverySampleKeptAndRefusesWhatItForgot) {
  MetricsGraph m(1000);
  std::vector<double> time, reference, output;
  for (int k = 0; k < 5000; ++k) {
    m.g.step();
    // The entity sampled its inputs at tick k: the values the sines computed then.
    const Tick t = m.g.now() - 1;
    time.push_back(static_cast<double>(t) * m.g.dt());
    reference.push_back(std::get<VectorXd>(m.g.signal("ref.out").value_at(t))[0]);
    output.push_back(std::get<VectorXd>(m.g.signal("out.out").value_at(t))[0]);
  }
  ASSERT_EQ(std::get<std::int64_t>(*m.metrics->call("samples", {})), 5000);
  const ErrorMetrics all = error_metrics(time, reference, output, 0.0, 1.0);
  const VectorXd got_all = m.call("errors", {Value(0.0), Value(1.0)});
  EXPECT_EQ(got_all[0], all.rms);
  EXPECT_EQ(got_all[1], all.peak);
  const double t0 = time[4200], t1 = time[4800];  // within the last 1000 samples
  const ErrorMetrics part = error_metrics(time, reference, output, t0, t1);
  const VectorXd got_part = m.call("errors", {Value(t0), Value(t1)});
  EXPECT_EQ(got_part[0], part.rms);
  EXPECT_EQ(got_part[1], part.peak);
  EXPECT_EQ(m.call("kept")[0], 1000.0);
  EXPECT_EQ(m.call("kept")[1], time[4000]);

  try {
    m.call("errors", {Value(time[100]), Value(time[4800])});
    FAIL() << "errors over forgotten samples answered";
  } catch (const Error& e) {
    EXPECT_EQ(e.where_part(), "metrics:errors");
    EXPECT_NE(std::string(e.what()).find("keeps only its last 1000 samples"), std::string::npos) << e.what();
    EXPECT_NE(e.hint_part().find("metrics.capacity"), std::string::npos) << e.hint_part();
  }
  EXPECT_THROW(m.call("steps", {Value(1.0)}), Error);
}

// Before the ring, the entity reserved its buffers and filled them tick by tick: a minor
// page fault every 512 samples per buffer (6401 in 2.4 s of balance on 30 joints).
TEST(TorqueMetricsEntity, ASteadyTickAllocatesNothingAndTakesNoPageFault) {
  MetricsGraph m(200'000);  // 20 s, the default: far more than this run fills
  m.g.run(100);             // warm-up: sizes the signals, runs prepare()
  long faults = minor_faults_of_this_thread();
  const long allocations = sotvsa::test::allocations_during([&] {
    for (int k = 0; k < 50'000; ++k) m.g.step();  // 5 s: fills 50 000 samples, 1.2 MB
  });
  faults = minor_faults_of_this_thread() - faults;
  std::printf("[measured] %ld allocations and %ld minor page faults in 50000 ticks\n", allocations, faults);
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(faults, 0);
  EXPECT_EQ(std::get<std::int64_t>(*m.metrics->call("samples", {})), 50'100);
}

}  // namespace
}  // namespace sotvsa::vsa
