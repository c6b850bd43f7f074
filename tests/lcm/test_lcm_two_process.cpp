// The two-process deployment over real UDP multicast, inside a private network namespace
// (scripts/lcm/two_process.sh creates and deletes it): process A runs the joint stage
// (VsaMpc + VsaSimulator for an AwAS hip and a MACCEPA knee), process B sends the
// references and receives the measured state. B's received torques are compared with
// the single-process run (scripts/lcm/single_process.lua) of the same graph.
//
// Tolerances, and why: the two processes pace themselves independently in real time,
// so B sees the joint stage through a round-trip delay d (found as the shift that best
// aligns the two runs, required to be at most 20 ms) that jitters with the machine's
// load. After the shift, the torques must agree to RMS <= 0.02 N m and max <= 0.25 N m
// (5 % of the 5 N m step: the steepest reference moves 0.0075 N m per tick, so this
// allows ~3 ms of extra delay during the ramp); once settled (last 50 ms) to 1e-3 N m,
// where no delay matters. A's watchdog must not trip while B runs, and must trip once
// B has stopped (its 50 ms timeout), falling back to zero torque.
//
// Skips (with the reason) where network namespaces cannot be made, or when the vsa
// plugin is not built.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace {

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
};

Csv read_csv(const std::string& path) {
  Csv c;
  std::ifstream f(path);
  std::string line;
  if (!std::getline(f, line)) return c;
  std::stringstream hs(line);
  for (std::string cell; std::getline(hs, cell, ',');) c.header.push_back(cell);
  while (std::getline(f, line)) {
    std::vector<double> row;
    std::stringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) row.push_back(std::strtod(cell.c_str(), nullptr));
    c.rows.push_back(std::move(row));
  }
  return c;
}

int shell(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

}  // namespace

TEST(TwoProcess, JointStageOverMulticastMatchesTheSingleProcessRun) {
  const std::string bin = std::string(SOTVSA_BINARY_DIR) + "/bin/sotvsa";
  if (!exists(std::string(SOTVSA_PLUGIN_BUILD_DIR) + "/vsa.so")) GTEST_SKIP() << "the vsa plugin is not built";
  const std::string out = "/tmp/sotvsa_lcm_two_process_" + std::to_string(::getpid());
  ASSERT_EQ(shell("mkdir -p " + out), 0);
  ASSERT_EQ(shell(bin + " scripts/lcm/single_process.lua " + out + "/single.csv 0.4 > " + out + "/single.log 2>&1"), 0);
  const int rc = shell("SOTVSA=" + bin + " scripts/lcm/two_process.sh " + out + " 0.4 > " + out + "/two.log 2>&1");
  if (rc == 77) {
    std::ifstream log(out + "/two.log");
    std::string why((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    shell("rm -rf " + out);
    GTEST_SKIP() << "no private network namespace here, the multicast test needs one: " << why;
  }
  ASSERT_EQ(rc, 0) << "two_process.sh failed; see " << out << "/two.log";

  const Csv s = read_csv(out + "/single.csv"), b = read_csv(out + "/references.csv"), a = read_csv(out + "/joint_stage.csv");
  ASSERT_EQ(s.rows.size(), 4000u);
  ASSERT_EQ(b.rows.size(), 4000u);
  const int s_tau[2] = {s.col("tau_2.out[0]"), s.col("tau_2.out[1]")};
  const int b_tau[2] = {b.col("state.tau[0]"), b.col("state.tau[1]")};
  const int b_src = b.col("state.source_tick");
  const int b_ref = b.col("tau_ref_2.out[0]"), s_ref = s.col("tau_ref_2.out[0]");

  // B's references are the single run's, tick for tick (same generators).
  for (std::size_t t = 0; t < 4000; ++t) ASSERT_EQ(b.rows[t][static_cast<std::size_t>(b_ref)], s.rows[t][static_cast<std::size_t>(s_ref)]);

  std::size_t first = 0;
  while (first < b.rows.size() && b.rows[first][static_cast<std::size_t>(b_src)] < 0) ++first;
  ASSERT_LT(first, 200u) << "B received no joint state in its first 20 ms";
  // Messages that arrived, from the processes' own counts (a tick can see two at once:
  // the writer threads send in small batches, so the traces show fewer fresh values).
  std::ifstream log(out + "/two.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  std::printf("%s", text.c_str());
  auto count_after = [&](const std::string& key) {
    const auto at = text.find(key);
    return at == std::string::npos ? -1L : std::strtol(text.c_str() + at + key.size(), nullptr, 10);
  };
  EXPECT_GE(count_after("references accepted "), 3800) << "A received too few of B's 4000 references";
  EXPECT_GE(count_after("state accepted "), 3800) << "B received too few joint states";

  // The delay that best aligns B's view with the single run.
  auto errors = [&](std::size_t d, double& rms, double& max) {
    double sum = 0;
    long n = 0;
    max = 0;
    for (std::size_t t = std::max(first, d); t < b.rows.size(); ++t)
      for (int k = 0; k < 2; ++k) {
        const double e = b.rows[t][static_cast<std::size_t>(b_tau[k])] - s.rows[t - d][static_cast<std::size_t>(s_tau[k])];
        sum += e * e;
        max = std::max(max, std::abs(e));
        ++n;
      }
    rms = std::sqrt(sum / static_cast<double>(n));
  };
  std::size_t best = 0;
  double best_rms = 1e300, best_max = 0;
  for (std::size_t d = 0; d <= 200; ++d) {
    double rms, max;
    errors(d, rms, max);
    if (rms < best_rms) best = d, best_rms = rms, best_max = max;
  }
  double settled = 0;
  for (std::size_t t = 3500; t < 4000; ++t)
    for (int k = 0; k < 2; ++k)
      settled = std::max(settled, std::abs(b.rows[t][static_cast<std::size_t>(b_tau[k])] -
                                           s.rows[t - best][static_cast<std::size_t>(s_tau[k])]));
  std::printf("two processes vs one: round-trip delay %zu ticks (%.1f ms); torque error after it: rms %.4f N m, "
              "max %.4f N m; settled %.2e N m\n",
              best, best * 0.1, best_rms, best_max, settled);
  EXPECT_LT(best, 200u);
  EXPECT_LE(best_rms, 0.02);
  EXPECT_LE(best_max, 0.25);
  EXPECT_LE(settled, 1e-3);

  // A's watchdog: quiet while B ran, tripped (zero torque references) after B stopped.
  const int a_to = a.col("references.timed_out"), a_src = a.col("references.source_tick");
  const int a_ref = a.col("references.tau_ref[0]");
  std::size_t a_first = 0, a_last = 0;
  for (std::size_t t = 0; t < a.rows.size(); ++t)
    if (a.rows[t][static_cast<std::size_t>(a_src)] >= 0) {
      if (!a_first) a_first = t;
      if (a.rows[t][static_cast<std::size_t>(a_src)] >= 3999) {
        a_last = t;
        break;
      }
    }
  ASSERT_GT(a_last, a_first) << "A never got B's last reference";
  for (std::size_t t = a_first; t <= a_last; ++t)
    ASSERT_EQ(a.rows[t][static_cast<std::size_t>(a_to)], 0.0) << "A's watchdog tripped at its tick " << t << " while B ran";
  const std::size_t after = a_last + 600;  // > 500 ticks later
  ASSERT_LT(after, a.rows.size());
  EXPECT_EQ(a.rows[after][static_cast<std::size_t>(a_to)], 1.0);
  EXPECT_EQ(a.rows[after][static_cast<std::size_t>(a_ref)], 0.0);
  shell("rm -rf " + out);
}
