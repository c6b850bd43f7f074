// The shell as a user meets it: commands typed on stdin, a script with arguments, -e,
// errors that leave the shell running, and Tab completion on a pseudo-terminal.
#include <gtest/gtest.h>

#include <pty.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <csignal>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

namespace {

const std::string kShell = std::string(SOTVSA_BINARY_DIR) + "/bin/sotvsa";

struct Result {
  std::string out;  // stdout and stderr together
  int status;
};

// Runs the shell with `args`, feeding `input` on stdin.
Result run_shell(const std::string& args, const std::string& input) {
  // One file per test process: ctest runs the tests of this program in parallel.
  const std::string in_path = ::testing::TempDir() + "sotvsa_stdin_" + std::to_string(getpid()) + ".txt";
  std::ofstream(in_path) << input;
  const std::string cmd = kShell + " " + args + " < " + in_path + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  const int status = pclose(p);
  return {out, WIFEXITED(status) ? WEXITSTATUS(status) : -1};
}

TEST(Shell, EvaluatesExpressionsTypedOnStdin) {
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "c = new('Constant', 'c', {value = {1, 2}})\n"
                                 "g = new('Gain', 'g', {k = 3})\n"
                                 "plug(c.out, g.u)\n"
                                 "g.out(0)\n"
                                 "1 + 1\n");
  EXPECT_NE(r.out.find("[3, 6]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n2\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.status, 0);
}

TEST(Shell, AnErrorPrintsItsLineAndTheShellGoesOn) {
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "g = new('Gain', 'g')\n"
                                 "g.k = 'fast'\n"
                                 "g.k = 4\n"
                                 "g.k\n");
  EXPECT_NE(r.out.find("parameter 'k' of g is a double, got a string"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n4.0\n"), std::string::npos) << r.out;  // the next commands still ran
}

TEST(Shell, ContinuesAMultiLineStatement) {
  const Result r = run_shell("", "for i = 1, 3 do\nprint('line', i)\nend\n");
  EXPECT_NE(r.out.find("line\t3"), std::string::npos) << r.out;
}

TEST(Shell, ACommandWithAWrongArgumentNamesIt) {
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "p = new('Polynomial', 'p')\n"
                                 "p:cubic(0, 1, 'soon', 1)\n");
  EXPECT_NE(r.out.find("argument 3 't0' of cubic must be a double, got a string"), std::string::npos) << r.out;
}

// Numbers that are not whole tick counts (inf, NaN, fractions, negatives, beyond 2^62) are
// refused with the value, instead of an undefined cast to an integer (run(1/0) used to
// return at once; a shell metamethod given a number crashed).
TEST(Shell, TickCountsThatAreNotWholeNumbersAreRefusedWithTheirValue) {
  const Result r = run_shell("", "run(1/0)\n"
                                 "run(-5)\n"
                                 "run{ticks = 1.7}\n"
                                 "run{seconds = 0/0}\n"
                                 "period(1, 2^70)\n"
                                 "getmetatable(run(1)).__tostring(5)\n"
                                 "now()\n");
  EXPECT_NE(r.out.find("run: the tick must be a whole number of ticks (|n| <= 2^62), got inf"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("run: cannot run a negative number of ticks (-5)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("run: ticks must be a whole number of ticks (|n| <= 2^62), got 1.7"), std::string::npos) << r.out;
  // 0/0 prints as nan or -nan (its sign bit is the platform's)
  EXPECT_NE(r.out.find("run: seconds / dt must be a whole number of ticks (|n| <= 2^62), got "), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("nan\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("period: the tick must be a whole number of ticks (|n| <= 2^62), got 1.18"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("bad argument #1 to '__tostring' (table expected, got number)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n1\n"), std::string::npos) << r.out;  // only run(1) ran; the shell went on
}

// A proxy's metamethod called on something else is a shell error, not a Lua error raised
// over the C++ frames of the call.
TEST(Shell, AProxysMetamethodCalledOnANumberSaysSo) {
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "s = new('Sine', 's')\n"
                                 "getmetatable(s).__index(5, 'x')\n"
                                 "getmetatable(s.out).__call(5)\n"
                                 "print('still here')\n");
  EXPECT_NE(r.out.find("an entity's method was called on number, not an entity"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("a signal's method was called on number, not a signal"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("still here"), std::string::npos) << r.out;
}

// A trace{} that is refused (an unwritable file, a second tracer on the same file, a
// fractional decimation) leaves the graph as it was: the existing tracer of that name
// keeps recording, and no half-built tracer is left behind.
TEST(Shell, ARefusedTraceKeepsTheExistingTracerAndLeavesNothingBehind) {
  const std::string csv = ::testing::TempDir() + "shell_trace_kept_" + std::to_string(getpid()) + ".csv";
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "s = new('Sine', 's')\n"
                                 "sink(s.out)\n"
                                 "trace{s.out, file = '" + csv + "', name = 'tk'}\n"
                                 "run(3)\n"
                                 "trace{s.out, file = '/nonexistent_dir/x.csv', name = 'tk'}\n"
                                 "trace{s.out, file = '" + csv + "', name = 'other'}\n"
                                 "trace{s.out, file = '" + csv + ".2', decimation = 2.5}\n"
                                 "run(3)\n"
                                 "tk:close()\n"
                                 "print('entities: ' .. tostring(entities()))\n");
  EXPECT_NE(r.out.find("trace: cannot write /nonexistent_dir/x.csv"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tracer tk already writes"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("decimation must be a whole number of ticks"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("entities: s, tk\n"), std::string::npos) << r.out;
  std::ifstream in(csv);
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_EQ(lines, 1 + 6) << "a header and the 6 ticks, both runs";
}

TEST(Shell, ReadingAnUnpluggedInputSaysWhatToDo) {
  const Result r = run_shell("", "load_plugin('std')\ng = new('Gain', 'g')\ng.out(0)\n");
  EXPECT_NE(r.out.find("input g.u (vector) is neither plugged nor set to a constant"), std::string::npos) << r.out;
}

TEST(Shell, RunsAChunkAndAScriptWithArguments) {
  const std::string script = ::testing::TempDir() + "sotvsa_args_" + std::to_string(getpid()) + ".lua";
  std::ofstream(script) << "print('args', arg[1], arg[2], select('#', ...))\n";
  const Result r = run_shell("-e \"print('chunk first')\" " + script + " a b", "");
  EXPECT_NE(r.out.find("chunk first"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("args\ta\tb\t2"), std::string::npos) << r.out;
  EXPECT_EQ(r.status, 0);
}

TEST(Shell, AFailingScriptExitsNonZero) {
  const Result r = run_shell("-e \"error('boom')\"", "");
  EXPECT_NE(r.out.find("boom"), std::string::npos);
  EXPECT_EQ(r.status, 1);
}

TEST(Shell, ChangesDuringABackgroundRunApplyBetweenTicks) {
  // An integrator of a constant rate runs in the background; the rate is changed from
  // the shell while it runs. The state keeps integrating, so it ends above what the
  // first rate alone would give, and every call returned.
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "i = new('Integrator', 'i')\n"
                                 "i.u = 1\n"
                                 "sink(i.x)\n"
                                 "start{seconds = 0.3, realtime = true}\n"
                                 "running()\n"
                                 "os.execute('sleep 0.1')\n"
                                 "i.u = 100\n"
                                 "s = wait()\n"
                                 "print('ticks', s.ticks, 'x', i.x(now())[1] > 1.0)\n");
  EXPECT_NE(r.out.find("true"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ticks\t3000\tx\ttrue"), std::string::npos) << r.out;
}

TEST(Shell, APeriodHoldsAnOutputBetweenItsUpdates) {
  // A sine sampled every 50 ticks (200 Hz under 10 kHz): tick 149 shows the value of 100.
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "s = new('Sine', 's', {frequency = 3})\n"
                                 "period(s, 50)\n"
                                 "print('held', s.out(149)[1] == s.out(100)[1], s.out(150)[1] ~= s.out(100)[1])\n");
  EXPECT_NE(r.out.find("held\ttrue\ttrue"), std::string::npos) << r.out;
}

TEST(Shell, HelpDescribesAnEntity) {
  const Result r = run_shell("", "load_plugin('std')\ns = new('Sine', 's')\nhelp(s)\n");
  EXPECT_NE(r.out.find("Sine 's'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frequency (double) = 1"), std::string::npos) << r.out;
}

// Tab completion needs a terminal: run the shell on a pseudo-terminal and type.
std::string read_for(int fd, std::chrono::milliseconds how_long, const std::string& until = {}) {
  std::string out;
  const auto end = std::chrono::steady_clock::now() + how_long;
  while (std::chrono::steady_clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 20) > 0) {
      char buf[1024];
      const ssize_t n = read(fd, buf, sizeof buf);
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
      if (!until.empty() && out.find(until) != std::string::npos) break;
    }
  }
  return out;
}

TEST(Shell, TabCompletesEntityMembersOnATerminal) {
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, nullptr, nullptr);
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    setenv("HOME", ::testing::TempDir().c_str(), 1);  // history file in a scratch folder
    setenv("TERM", "dumb", 1);
    execl(kShell.c_str(), kShell.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  read_for(master, std::chrono::milliseconds(3000), "> ");
  const std::string setup = "load_plugin('std'); sine = new('Sine', 'sine', {frequency = 7})\n";
  ASSERT_GT(write(master, setup.data(), setup.size()), 0);
  read_for(master, std::chrono::milliseconds(3000), "> ");
  const std::string typed = "sine.freq\t";  // Tab: completes to sine.frequency
  ASSERT_GT(write(master, typed.data(), typed.size()), 0);
  std::string out = read_for(master, std::chrono::milliseconds(500));
  ASSERT_GT(write(master, "\n", 1), 0);
  out += read_for(master, std::chrono::milliseconds(3000), "7.0");
  EXPECT_NE(out.find("sine.frequency"), std::string::npos) << out;  // the completed word, echoed
  EXPECT_NE(out.find("7.0"), std::string::npos) << out;             // and its value
  const std::string quit = "quit()\n";
  ASSERT_GT(write(master, quit.data(), quit.size()), 0);
  // Never hang the suite on a shell that did not leave: wait 5 s, then kill it.
  int status = 0;
  bool exited = false;
  for (int i = 0; i < 500 && !exited; ++i) {
    read_for(master, std::chrono::milliseconds(10));  // drain the terminal
    exited = waitpid(pid, &status, WNOHANG) == pid;
    if (!exited) usleep(10000);  // read_for returns at once once the terminal is closed
  }
  if (!exited) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
  close(master);
  EXPECT_TRUE(exited) << "the shell did not leave on quit()";
}

}  // namespace
