// The TorqueMetrics entity: its answers are the batch metrics of the series it read (every
// sample kept, independently recorded here), a question outside the samples it keeps is an
// error that says which and what to set, and a steady tick neither allocates nor takes a
// page fault (its ring is written through when sized, not filled page by page).
// TorqueMetricsBank (N joints from stacked signals): each joint's answers are the
// statistics computed here from the samples it read, and those of a TorqueMetrics on that
// joint fed through Selections (the wiring it replaces), bit for bit; the same refusals;
// and its steady tick neither allocates nor takes a page fault. The faults are counted after
// the code and stack are brought in, as a real-time run brings them in (mlockall).
#include <gtest/gtest.h>

#include "vsa/math/tracking_metrics.hpp"

#include "sotvsa/kernel/error.hpp"
#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"

#include "allocation_counter.hpp"
#include "realtime_memory.hpp"

#include <sys/resource.h>

#include <cmath>
#include <string>
#include <vector>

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
  sotvsa::test::map_like_a_realtime_run();  // the code and stack, as a paced run's mlockall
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

// N joints' references, outputs, iterations and faults as stacked vectors (one generator
// per joint, concatenated), into a TorqueMetricsBank and, through Selections, into one
// TorqueMetrics per joint (the wiring the bank replaces in hrp2.joint_stage).
struct BankGraph {
  static constexpr int kJoints = 3;
  Graph g;
  Entity* bank;
  std::vector<Entity*> single;
  // The stacked signal of kJoints generators: "<name>.out" (a Concatenation chain).
  std::string stacked(const std::string& name, const char* cls, const std::vector<std::vector<std::pair<const char*, double>>>& params) {
    std::string prev;
    for (int j = 0; j < kJoints; ++j) {
      const std::string gen = name + "_" + std::to_string(j);
      auto& e = g.create(cls, gen);
      for (const auto& [key, value] : params[static_cast<std::size_t>(j)]) e.set_parameter(key, Value(value));
      if (j == 0) {
        prev = gen + ".out";
        continue;
      }
      const std::string cat = name + "_cat_" + std::to_string(j);
      g.create("Concatenation", cat);
      g.plug(prev, cat + ".a");
      g.plug(gen + ".out", cat + ".b");
      prev = cat + ".out";
    }
    return prev;
  }
  BankGraph(std::int64_t capacity, bool with_singles) {
    PluginLoader::instance().load("std");
    PluginLoader::instance().load("vsa");
    // References with steps (for steps()), outputs lagging them as sines, iterations 0..6,
    // faults as pulses (each joint its own).
    ref = stacked("ref", "PulseTrain", {{{"amplitude", 10.0}, {"period", 0.04}, {"duty", 0.5}},
                                        {{"amplitude", -5.0}, {"period", 0.03}, {"duty", 0.3}, {"offset", 2.0}},
                                        {{"amplitude", 8.0}, {"period", 0.05}, {"duty", 0.6}, {"offset", -4.0}}});
    out = stacked("out", "Sine", {{{"amplitude", 9.0}, {"frequency", 25.0}},
                                  {{"amplitude", 4.0}, {"frequency", 31.0}, {"offset", 1.5}},
                                  {{"amplitude", 7.0}, {"frequency", 19.0}, {"phase", 0.5}, {"offset", -3.0}}});
    iterations = stacked("it", "Sine", {{{"amplitude", 3.4}, {"frequency", 70.0}, {"offset", 3.0}},
                                        {{"amplitude", 2.0}, {"frequency", 45.0}, {"offset", 2.5}},
                                        {{"amplitude", 1.0}, {"frequency", 90.0}, {"offset", 1.0}}});
    faults = stacked("fault", "PulseTrain", {{{"amplitude", 1.0}, {"period", 0.07}, {"duty", 0.01}},
                                             {{"amplitude", 1.0}, {"period", 0.11}, {"duty", 0.02}, {"start", 0.05}},
                                             {{"amplitude", 0.0}, {"period", 1.0}}});
    auto& us = g.create("Sine", "solve_us");
    us.set_parameter("amplitude", Value(5.0));
    us.set_parameter("frequency", Value(13.0));
    us.set_parameter("offset", Value(30.0));
    bank = &g.create("TorqueMetricsBank", "bank");
    bank->set_parameter("capacity", Value(capacity));
    bank->set_parameter("size", Value(std::int64_t{kJoints}));
    g.plug(ref, "bank.ref");
    g.plug(out, "bank.out");
    g.plug(iterations, "bank.iterations");
    g.plug("solve_us.out", "bank.solve_us");
    g.plug(faults, "bank.faults");
    if (!with_singles) return;
    for (int j = 0; j < kJoints; ++j) {
      const std::string s = std::to_string(j);
      auto& m = g.create("TorqueMetrics", "single_" + s);
      m.set_parameter("capacity", Value(capacity));
      for (const auto& [what, from] : {std::pair<std::string, std::string>{"ref", ref}, {"out", out}, {"iterations", iterations}}) {
        auto& sel = g.create("Selection", what + "_sel_" + s);
        sel.set_parameter("start", Value(std::int64_t{j}));
        sel.set_parameter("length", Value(std::int64_t{1}));
        g.plug(from, what + "_sel_" + s + ".u");
        g.plug(what + "_sel_" + s + ".out", "single_" + s + "." + what);
      }
      g.plug("solve_us.out", "single_" + s + ".solve_us");
      single.push_back(&m);
    }
  }
  VectorXd vector_at(const std::string& path, Tick t) { return std::get<VectorXd>(g.signal(path).value_at(t)); }
  static VectorXd as_vector(const std::optional<Value>& v) {
    if (const auto* d = std::get_if<double>(&*v)) return VectorXd::Constant(1, *d);
    return std::get<VectorXd>(*v);
  }
  VectorXd ask_bank(const std::string& command, int joint, std::vector<Value> args = {}) {
    args.insert(args.begin(), Value(std::int64_t{joint}));
    return as_vector(bank->call(command, args));
  }
  VectorXd ask_single(const std::string& command, int joint, const std::vector<Value>& args = {}) {
    return as_vector(single[static_cast<std::size_t>(joint)]->call(command, args));
  }
  std::string ref, out, iterations, faults;
};

// What was sampled at each tick, per joint, read back from the sources.
struct Samples {
  std::vector<double> time;
  std::vector<std::vector<double>> ref, out, iterations, faults;
  std::vector<double> solve_us;
};

void step_and_record(BankGraph& m, Samples& s, int ticks) {
  s.ref.resize(BankGraph::kJoints);
  s.out.resize(BankGraph::kJoints);
  s.iterations.resize(BankGraph::kJoints);
  s.faults.resize(BankGraph::kJoints);
  for (int k = 0; k < ticks; ++k) {
    m.g.step();
    const Tick t = m.g.now() - 1;  // the tick the entities sampled
    s.time.push_back(static_cast<double>(t) * m.g.dt());
    const VectorXd r = m.vector_at(m.ref, t), o = m.vector_at(m.out, t), it = m.vector_at(m.iterations, t),
                   f = m.vector_at(m.faults, t);
    s.solve_us.push_back(m.vector_at("solve_us.out", t)[0]);
    for (int j = 0; j < BankGraph::kJoints; ++j) {
      s.ref[j].push_back(r[j]);
      s.out[j].push_back(o[j]);
      s.iterations[j].push_back(it[j]);
      s.faults[j].push_back(f[j]);
    }
  }
}

TEST(TorqueMetricsBankEntity, EachJointAnswersItsOwnSamplesAndWhatATorqueMetricsOnItAnswers) {
  BankGraph m(1000, true);
  Samples s;
  step_and_record(m, s, 5000);
  const std::size_t n = s.time.size(), kept_from = n - 1000;
  ASSERT_EQ(std::get<std::int64_t>(*m.bank->call("samples", {})), 5000);
  const VectorXd kept = BankGraph::as_vector(m.bank->call("kept", {}));
  EXPECT_EQ(kept[0], 1000.0);
  EXPECT_EQ(kept[1], s.time[kept_from]);
  EXPECT_EQ(kept[2], s.time.back());
  int faults_seen = 0;
  for (int j = 0; j < BankGraph::kJoints; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j));
    // The statistics, straight from the samples (summed in time order, as the record sums:
    // the same rounding, so equal to the bit).
    auto direct_errors = [&](std::size_t from, std::size_t to) {
      double sum = 0.0, peak = 0.0;
      for (std::size_t i = from; i < to; ++i) {
        const double e = s.out[j][i] - s.ref[j][i];
        sum += e * e;
        peak = std::max(peak, std::abs(e));
      }
      return std::pair{std::sqrt(sum / static_cast<double>(to - from)), peak};
    };
    const auto [rms_all, peak_all] = direct_errors(0, n);
    const VectorXd all = m.ask_bank("errors", j, {Value(0.0), Value(1.0)});
    EXPECT_EQ(all[0], rms_all);
    EXPECT_EQ(all[1], peak_all);
    const auto [rms_part, peak_part] = direct_errors(4200, 4801);  // within the kept samples
    const VectorXd part = m.ask_bank("errors", j, {Value(s.time[4200]), Value(s.time[4800])});
    EXPECT_EQ(part[0], rms_part);
    EXPECT_EQ(part[1], peak_part);
    double it_sum = 0.0, us_sum = 0.0, us_max = 0.0;
    int it_max = 0, faults = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const int it = static_cast<int>(s.iterations[j][i]);
      it_sum += it;
      it_max = std::max(it_max, it);
      us_sum += s.solve_us[i];
      us_max = std::max(us_max, s.solve_us[i]);
      faults += s.faults[j][i] != 0.0;
    }
    const VectorXd solver = m.ask_bank("solver", j);
    EXPECT_EQ(solver[0], it_sum / static_cast<double>(n));
    EXPECT_EQ(solver[1], it_max);
    EXPECT_EQ(solver[2], us_sum / static_cast<double>(n));
    EXPECT_EQ(solver[3], us_max);
    EXPECT_EQ(solver[4], faults);
    faults_seen += faults;

    // The wiring it replaces: a TorqueMetrics on the joint through Selections (its fault
    // input is a bool: compared on the figures it has).
    for (const auto& [t0, t1] : {std::pair{0.0, 1.0}, {s.time[4200], s.time[4800]}, {s.time[kept_from], 1.0}}) {
      const VectorXd a = m.ask_bank("errors", j, {Value(t0), Value(t1)}), b = m.ask_single("errors", j, {Value(t0), Value(t1)});
      EXPECT_EQ(a[0], b[0]);
      EXPECT_EQ(a[1], b[1]);
    }
    const VectorXd single_solver = m.ask_single("solver", j);
    for (int k = 0; k < 4; ++k) EXPECT_EQ(solver[k], single_solver[k]) << "solver()[" << k << "]";
    for (const double band : {0.5, 3.0, 12.0}) {
      const double t_event = s.time[4500];
      EXPECT_EQ(m.ask_bank("recovery", j, {Value(t_event), Value(band)})[0],
                m.ask_single("recovery", j, {Value(t_event), Value(band)})[0]);
    }
    // Refused as the TorqueMetrics refuses, naming the bank and its capacity.
    try {
      m.ask_bank("errors", j, {Value(s.time[100]), Value(s.time[4800])});
      FAIL() << "errors over forgotten samples answered";
    } catch (const Error& e) {
      EXPECT_EQ(e.where_part(), "bank:errors");
      EXPECT_NE(std::string(e.what()).find("keeps only its last 1000 samples"), std::string::npos) << e.what();
      EXPECT_NE(e.hint_part().find("bank.capacity"), std::string::npos) << e.hint_part();
    }
    EXPECT_THROW(m.ask_bank("steps", j, {Value(1.0)}), Error);
    EXPECT_THROW(m.ask_single("steps", j, {Value(1.0)}), Error);
  }
  EXPECT_GT(faults_seen, 0);
  // A joint it does not have is an error naming the range.
  try {
    m.ask_bank("errors", 3, {Value(0.0), Value(1.0)});
    FAIL() << "joint 3 of 3 answered";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no joint 3"), std::string::npos) << e.what();
    EXPECT_NE(e.hint_part().find("[0, 2]"), std::string::npos) << e.hint_part();
  }
  EXPECT_THROW(m.ask_bank("errors", -1, {Value(0.0), Value(1.0)}), Error);
}

// steps() and the window queries with every sample kept, against a TorqueMetrics per joint
// and the batch step_metrics() on the samples read here.
TEST(TorqueMetricsBankEntity, StepsWithEverySampleKeptAreEachJointsOwn) {
  BankGraph m(10'000, true);
  Samples s;
  step_and_record(m, s, 3000);
  for (int j = 0; j < BankGraph::kJoints; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j));
    const auto want = step_metrics(s.time, s.ref[j], s.out[j], 1.0);
    ASSERT_GT(want.size(), 10u);
    const auto got = m.bank->call("steps", {Value(std::int64_t{j}), Value(1.0)});
    const auto& rows = std::get<Eigen::MatrixXd>(*got);
    ASSERT_EQ(static_cast<std::size_t>(rows.rows()), want.size());
    for (std::size_t i = 0; i < want.size(); ++i) {
      const auto r = static_cast<Eigen::Index>(i);
      EXPECT_EQ(rows(r, 0), want[i].time);
      EXPECT_EQ(rows(r, 1), want[i].from);
      EXPECT_EQ(rows(r, 2), want[i].to);
      EXPECT_EQ(rows(r, 3), want[i].rise_time);
      EXPECT_EQ(rows(r, 4), want[i].overshoot);
      EXPECT_EQ(rows(r, 5), want[i].settle_error);
    }
    EXPECT_EQ(std::get<Eigen::MatrixXd>(*m.single[static_cast<std::size_t>(j)]->call("steps", {Value(1.0)})), rows);
    const double t_event = s.time[1000];
    EXPECT_EQ(m.ask_bank("recovery", j, {Value(t_event), Value(2.0)})[0],
              recovery_time(s.time, s.ref[j], s.out[j], t_event, 2.0));
  }
  // clear() forgets every joint's record.
  m.bank->call("clear", {});
  EXPECT_EQ(std::get<std::int64_t>(*m.bank->call("samples", {})), 0);
  EXPECT_EQ(m.ask_bank("errors", 1, {Value(0.0), Value(1.0)})[0], 0.0);
}

TEST(TorqueMetricsBankEntity, ASteadyTickAllocatesNothingAndTakesNoPageFault) {
  BankGraph m(200'000, false);  // 20 s: far more than this run fills
  m.g.run(100);                 // warm-up: sizes the signals, runs prepare()
  // The code and the stack brought in, as a paced run's mlockall and stack prefault do:
  // without it, the counted loop's first return (to a page of this function not run
  // before) faulted whenever fault-around had not mapped that page (docs/realtime.md,
  // "Page faults").
  sotvsa::test::map_like_a_realtime_run();
  long faults = minor_faults_of_this_thread();
  const long allocations = sotvsa::test::allocations_during([&] {
    for (int k = 0; k < 50'000; ++k) m.g.step();  // 5 s: fills 50 000 samples of 3 joints
  });
  faults = minor_faults_of_this_thread() - faults;
  std::printf("[measured] %ld allocations and %ld minor page faults in 50000 ticks\n", allocations, faults);
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(faults, 0);
  EXPECT_EQ(std::get<std::int64_t>(*m.bank->call("samples", {})), 50'100);
}

}  // namespace
}  // namespace sotvsa::vsa
