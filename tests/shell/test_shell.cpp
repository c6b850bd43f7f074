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
#include <cstdlib>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <string>

namespace {

const std::string kShell = std::string(SOTVSA_BINARY_DIR) + "/bin/sotvsa";

struct Result {
  std::string out;  // stdout and stderr together
  int status;
};

// A file of the test's temporary folder, <stem>_<pid><extension>: one per test process,
// since ctest runs the tests of this program in parallel.
std::string temp_file(const std::string& stem, const std::string& extension) {
  return ::testing::TempDir() + stem + "_" + std::to_string(getpid()) + extension;
}

// Runs the shell with `args`, feeding `input` on stdin.
Result run_shell(const std::string& args, const std::string& input) {
  const std::string in_path = temp_file("sotvsa_stdin", ".txt");
  std::ofstream(in_path) << input;
  const std::string cmd = kShell + " " + args + " < " + in_path + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  const int status = pclose(p);
  return {out, WIFEXITED(status) ? WEXITSTATUS(status) : -1};
}

// Whether the shell's output shows every one of `pieces`; a failure names those it lacks,
// then the whole output.
::testing::AssertionResult shows(const std::string& out, std::initializer_list<std::string> pieces) {
  std::string lacking;
  for (const std::string& piece : pieces)
    if (out.find(piece) == std::string::npos) lacking += "\n  \"" + piece + "\"";
  if (lacking.empty()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "the output lacks" << lacking << "\nthe output:\n" << out;
}

TEST(Shell, EvaluatesExpressionsTypedOnStdin) {
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "c = new('Constant', 'c', {value = {1, 2}})\n"
                                 "g = new('Gain', 'g', {k = 3})\n"
                                 "plug(c.out, g.u)\n"
                                 "g.out(0)\n"
                                 "1 + 1\n");
  EXPECT_TRUE(shows(r.out, {
      "[3, 6]",
      "\n2\n"
  }));
  EXPECT_EQ(r.status, 0);
}

TEST(Shell, ARunReturnsItsComputeHistogramAndWorstTick) {
  // The histogram's bins hold every tick once; the worst tick is one of the run's.
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "s = new('Sine', 's'); sink(s.out)\n"
                                 "t0 = now(); st = run{ticks = 500}\n"
                                 "n = 0; for _, b in ipairs(st.compute_histogram) do n = n + b[3]; "
                                 "assert(b[1] < b[2]) end\n"
                                 "print('binned', n + st.compute_histogram.overflow)\n"
                                 "print('worst in run', st.worst_tick >= t0 and st.worst_tick < t0 + 500)\n");
  EXPECT_TRUE(shows(r.out, {
      "binned\t500",
      "worst in run\ttrue"
  }));
  EXPECT_EQ(r.status, 0);
}

TEST(Shell, AnErrorPrintsItsLineAndTheShellGoesOn) {
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "g = new('Gain', 'g')\n"
                                 "g.k = 'fast'\n"
                                 "g.k = 4\n"
                                 "g.k\n");
  EXPECT_TRUE(shows(r.out, {
      "parameter 'k' of g is a double, got a string",
      "\n4.0\n"  // the next commands still ran
  }));
}

TEST(Shell, ContinuesAMultiLineStatement) {
  const Result r = run_shell("", "for i = 1, 3 do\nprint('line', i)\nend\n");
  EXPECT_TRUE(shows(r.out, {"line\t3"}));
}

TEST(Shell, ACommandWithAWrongArgumentNamesIt) {
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "p = new('Polynomial', 'p')\n"
                                 "p:cubic(0, 1, 'soon', 1)\n");
  EXPECT_TRUE(shows(r.out, {"argument 3 't0' of cubic must be a double, got a string"}));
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
  EXPECT_TRUE(shows(r.out, {
      "run: the tick must be a whole number of ticks (|n| <= 2^62), got inf",
      "run: cannot run a negative number of ticks (-5)",
      "run: ticks must be a whole number of ticks (|n| <= 2^62), got 1.7",
      // 0/0 prints as nan or -nan (its sign bit is the platform's)
      "run: seconds / dt must be a whole number of ticks (|n| <= 2^62), got ",
      "nan\n",
      "period: the tick must be a whole number of ticks (|n| <= 2^62), got 1.18",
      "bad argument #1 to '__tostring' (table expected, got number)",
      "\n1\n"  // only run(1) ran; the shell went on
  }));
}

// A proxy's metamethod called on something else is a shell error, not a Lua error raised
// over the C++ frames of the call.
TEST(Shell, AProxysMetamethodCalledOnANumberSaysSo) {
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "s = new('Sine', 's')\n"
                                 "getmetatable(s).__index(5, 'x')\n"
                                 "getmetatable(s.out).__call(5)\n"
                                 "print('still here')\n");
  EXPECT_TRUE(shows(r.out, {
      "an entity's method was called on number, not an entity",
      "a signal's method was called on number, not a signal",
      "still here"
  }));
}

// A trace{} that is refused (an unwritable file, a second tracer on the same file, a
// fractional decimation) leaves the graph as it was: the existing tracer of that name
// keeps recording, and no half-built tracer is left behind.
TEST(Shell, ARefusedTraceKeepsTheExistingTracerAndLeavesNothingBehind) {
  const std::string csv = temp_file("shell_trace_kept", ".csv");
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
  EXPECT_TRUE(shows(r.out, {
      "trace: cannot write /nonexistent_dir/x.csv",
      "tracer tk already writes",
      "decimation must be a whole number of ticks",
      "entities: s, tk\n"
  }));
  std::ifstream in(csv);
  int lines = 0;
  for (std::string line; std::getline(in, line);) ++lines;
  EXPECT_EQ(lines, 1 + 6) << "a header and the 6 ticks, both runs";
}

// A scratch folder per test, for HOME (the history file) and traces.
std::string scratch_dir(const std::string& what) {
  std::string templ = ::testing::TempDir() + "sotvsa_" + what + "_XXXXXX";
  const char* made = mkdtemp(templ.data());
  return made ? std::string(made) : std::string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A graph saved from one shell, loaded in another: what the first printed after save()
// said it wrote, and what a fresh shell prints running the saved script then `describe`.
// The two must be the same.
std::string after_the_save(const Result& first) {
  const std::size_t said = first.out.find("save: wrote");
  EXPECT_NE(said, std::string::npos) << first.out;
  return first.out.substr(first.out.find('\n', said) + 1);
}
Result run_saved(const std::string& saved, const std::string& describe) {
  return run_shell("", "dofile('" + saved + "')\n" + describe);
}

// A second trace{} on the same file (the same default tracer name) replaced the first
// without a word, and a column was lost: it is refused, the first tracer keeps
// recording, and replace = true says the replacement is meant.
TEST(Shell, ASecondTraceOnTheSameFileIsRefusedUnlessReplaceIsSaid) {
  const std::string csv = temp_file("shell_trace_twice", ".csv");
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "s = new('Sine', 's'); c = new('Constant', 'c')\n"
                                 "first = trace{s.out, file = '" + csv + "'}\n"
                                 "trace{c.out, file = '" + csv + "'}\n"
                                 "run(3)\n"
                                 "first:close()\n"
                                 "print('header', io.open('" + csv + "'):read('l'))\n"
                                 "again = trace{c.out, file = '" + csv + "', replace = true}\n"
                                 "run(2); again:close()\n"
                                 "print('replaced', io.open('" + csv + "'):read('l'))\n");
  EXPECT_TRUE(shows(r.out, {
      "already records s.out into " + csv + "; a second trace{} would replace it and lose its columns",
      "header\ttick,time,s.out",
      "replaced\ttick,time,c.out"  // when asked
  }));
}

// Deleting an entity others read from during a background run was accepted without a
// word (the MPC bank's deletion zeroed the motor commands): it is refused naming the
// readers, the run goes on; forced, or when idle, it is done and said. A traced
// entity's deletion says its columns are nan from now on.
TEST(Shell, DeletingAnEntityOthersReadFromSaysWhatHappens) {
  const std::string csv = temp_file("shell_delete_traced", ".csv");
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "c = new('Constant', 'c'); k = new('Gain', 'k'); i = new('Integrator', 'i')\n"
                                 "plug(c.out, k.u); plug(k.out, i.u); sink(i.x)\n"
                                 "start{seconds = 2, realtime = true}\n"
                                 "delete(k)\n"
                                 "print('still running', running())\n"
                                 "stop()\n"
                                 "trace{c.out, file = '" + csv + "'}\n"
                                 "delete(c)\n"
                                 "print('entities', entities())\n");
  EXPECT_TRUE(shows(r.out, {
      "delete: cannot delete k while the graph runs: its outputs feed i.u <- k.out",
      "stop() first, unplug those inputs, or delete(k, true)",
      "still running\ttrue",
      "delete: c was traced: trace_shell_delete_traced_",
      "those columns are nan from now on",
      "entities\tk, i, trace_shell_delete_traced_"
  }));
}

// dot("g.jpg") wrote DOT text into a .jpg, and every dot() printed the whole DOT source
// (2282 lines for balance): it renders a JPEG, says the path, and an unknown extension
// is refused with the supported ones.
TEST(Shell, DotRendersTheFormatItsExtensionNamesAndPrintsOnlyThePath) {
  const std::string jpg = temp_file("shell_dot", ".jpg");
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "s = new('Sine', 's'); k = new('Gain', 'k'); plug(s.out, k.u)\n"
                                 "dot('" + jpg + "')\n"
                                 "dot('" + jpg + ".xyz')\n"
                                 "print('text', dot():sub(1, 7))\n");
  const std::string image = slurp(jpg);
  ASSERT_GE(image.size(), 3u) << r.out;
  EXPECT_EQ(image.substr(0, 3), std::string("\xFF\xD8\xFF")) << "not a JPEG";
  EXPECT_TRUE(shows(r.out, {
      "dot: wrote " + jpg + "\n",
      "cannot tell what to write from '.xyz'",
      ".png, .svg, .pdf, .jpg"
  }));
  EXPECT_EQ(r.out.find("digraph"), r.out.rfind("digraph")) << "the text printed only when asked: " << r.out;
  EXPECT_TRUE(shows(r.out, {"text\tdigraph"}));
}

// What dynamic-graph users expect: an entity's signals as a table, a signal's time stamp
// (the tick it was last computed), the sinks, and what a tracer records.
TEST(Shell, IntrospectionGivesSignalsTicksSinksAndWhatATracerRecords) {
  const std::string csv = temp_file("shell_records", ".csv");
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "s = new('Sine', 's'); k = new('Gain', 'k'); plug(s.out, k.u)\n"
                                 "n = 0; for name, sig in pairs(k.signals) do n = n + 1; assert(sig.path == 'k.' .. name) end\n"
                                 "print('signals', n, k.signals)\n"
                                 "print('before', k.out.tick)\n"
                                 "k.out(5)\n"
                                 "print('after', k.out.tick, k.u.tick, s.out.tick)\n"
                                 "sink(k.out); sink(s.out)\n"
                                 "t = trace{s.out, k.out, file = '" + csv + "'}\n"
                                 "print('sinks', sinks())\n"
                                 "print('records', records(t))\n");
  EXPECT_TRUE(shows(r.out, {
      "signals\t2\tin u (vector), out out (vector)",
      "before\tnil",
      "after\t5\t5\t5",
      "sinks\tk.out, s.out",
      "records\ts.out, k.out"
  }));
}

// save("g.lua") writes a script that rebuilds the graph: loaded into a fresh shell it
// gives the same entities, parameters, constants, periods, plugs, sinks and tracers,
// and the same values, bit for bit, after running the same ticks.
TEST(Shell, ASavedGraphLoadedInAFreshShellIsTheSameGraph) {
  const std::string dir = scratch_dir("save");
  const std::string saved = dir + "/graph.lua";
  // Everything a graph has, described the same way in both shells.
  const std::string describe =
      "for _, n in ipairs(entities()) do help(get(n)) end\n"
      "print('sinks', sinks()); print('records', records(E.trace_loop))\n"
      "stats = run(300)\n"
      "print('held', E.s.out.tick)\n"  // 250: the period of 50 ticks came back with the script
      "x, y = E.i.x(), E.q.out()\n"
      "print(string.format('values %.17g %.17g %.17g %.17g', x[1], x[2], y[1], y[2]))\n";
  const Result first = run_shell("", "load_plugin('std')\n"
                                     "s = new('Sine', 's', {frequency = 5, amplitude = 2, size = 2, phase = 0.3})\n"
                                     "k = new('Gain', 'k', {matrix = {{1, 0.5}, {0, 2}}})\n"
                                     "e = new('Sum', 'e', {sign = -1})\n"
                                     "i = new('Integrator', 'i', {initial = {0.5, -0.25}})\n"
                                     "plug(s.out, k.u); plug(k.out, e.a); plug(i.x, e.b); plug(e.out, i.u)\n"
                                     "c = new('Constant', 'c', {value = {1, 2}})\n"
                                     "q = new('Sum', 'q'); plug(c.out, q.a); q.b = {0.1, 1/3}\n"
                                     "period(s, 50)\n"
                                     "sink(i.x); sink(q.out)\n"
                                     "trace{i.x, s.out, file = '" + dir + "/loop.csv'}\n"
                                     "save('" + saved + "')\n" + describe);
  const Result second = run_saved(saved, describe);
  ASSERT_TRUE(shows(first.out, {"save: wrote " + saved}));
  const std::string from = after_the_save(first);
  EXPECT_TRUE(shows(from, {
      "values ",
      "<- k.out",  // the plugs are described
      "sinks\ti.x, q.out",
      "held\t250"
  }));
  EXPECT_EQ(second.out, from) << "saved script:\n" << slurp(saved);
  EXPECT_EQ(second.status, 0);
}

// Rate groups from Lua: assign with boundaries, a tracer that records a slow signal as
// the base group sees it, the run's statistics per group, a refused cross-group plug,
// and a saved graph that rebuilds its groups and boundaries.
TEST(Shell, RateGroupsAreBuiltRunAndSavedFromLua) {
  const std::string dir = scratch_dir("groups");
  const std::string saved = dir + "/groups.lua";
  const std::string describe =
      "st = run{ticks = 300, threads = true}\n"
      "print('ticks', st.groups.slow.ticks, st.groups.slow.threaded, st.reproducible)\n"
      "print('groups', groups(), group('slow').period, group('slow').latency)\n"
      "y = E.k_out_to_base.out()\n"
      "print(string.format('value %.17g', y[1]))\n";
  const Result first = run_shell("", "load_plugin('std')\n"
                                     "s = new('Sine', 's', {frequency = 3}); k = new('Gain', 'k', {matrix = {{2}}})\n"
                                     "i = new('Integrator', 'i'); plug(s.out, k.u); plug(k.out, i.u)\n"
                                     "group('slow', {period = 10, latency = 5})\n"
                                     "b = assign({k}, 'slow', {boundaries = true})\n"
                                     "print('made', #b, b[1], b[2])\n"
                                     "ok, err = pcall(plug, s.out, k.u)\n"
                                     "print('refused', ok, err:find('only through a boundary', 1, true) ~= nil)\n"
                                     "sink(i.x)\n"
                                     "t = trace{k.out, i.x, file = '" + dir + "/g.csv'}\n"
                                     "print('records', records(t))\n"
                                     "save('" + saved + "')\n" + describe);
  EXPECT_TRUE(shows(first.out, {
      "made\t2\tBoundary 's_out_to_slow'\tBoundary 'k_out_to_base'",
      "group slow: every 10 ticks, latency 5",
      "refused\tfalse\ttrue",
      "records\tk.out, i.x",
      // ticks 0..290 computed, 0..290 applied by tick 295: 30 results
      "ticks\t30\ttrue\ttrue",
      "groups\tbase, slow\t10\t5"
  }));
  EXPECT_EQ(run_saved(saved, describe).out, after_the_save(first)) << "saved script:\n" << slurp(saved);
  // the CSV's column is named after the slow signal
  std::ifstream csv(dir + "/g.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "tick,time,k.out[0],i.x[0]");
}

TEST(Shell, ReadingAnUnpluggedInputSaysWhatToDo) {
  const Result r = run_shell("", "load_plugin('std')\ng = new('Gain', 'g')\ng.out(0)\n");
  EXPECT_TRUE(shows(r.out, {"input g.u (vector) is neither plugged nor set to a constant"}));
}

TEST(Shell, RunsAChunkAndAScriptWithArguments) {
  const std::string script = temp_file("sotvsa_args", ".lua");
  std::ofstream(script) << "print('args', arg[1], arg[2], select('#', ...))\n";
  const Result r = run_shell("-e \"print('chunk first')\" " + script + " a b", "");
  EXPECT_TRUE(shows(r.out, {
      "chunk first",
      "args\ta\tb\t2"
  }));
  EXPECT_EQ(r.status, 0);
}

TEST(Shell, AFailingScriptExitsNonZero) {
  const Result r = run_shell("-e \"error('boom')\"", "");
  EXPECT_TRUE(shows(r.out, {"boom"}));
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
  EXPECT_TRUE(shows(r.out, {
      "true",
      "ticks\t3000\tx\ttrue"
  }));
}

TEST(Shell, APeriodHoldsAnOutputBetweenItsUpdates) {
  // A sine sampled every 50 ticks (200 Hz under 10 kHz): tick 149 shows the value of 100.
  const Result r = run_shell("", "load_plugin('std')\n"
                                 "s = new('Sine', 's', {frequency = 3})\n"
                                 "period(s, 50)\n"
                                 "print('held', s.out(149)[1] == s.out(100)[1], s.out(150)[1] ~= s.out(100)[1])\n");
  EXPECT_TRUE(shows(r.out, {"held\ttrue\ttrue"}));
}

TEST(Shell, HelpDescribesAnEntity) {
  const Result r = run_shell("", "load_plugin('std')\ns = new('Sine', 's')\nhelp(s)\n");
  EXPECT_TRUE(shows(r.out, {
      "Sine 's'",
      "frequency (double) = 1"
  }));
}

// The interactive shell needs a terminal: run it on a pseudo-terminal and type, as a
// user does (Ctrl-C is the byte 0x03, which the terminal turns into SIGINT).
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

class Terminal {
public:
  explicit Terminal(const std::string& home) {
    pid_ = forkpty(&master_, nullptr, nullptr, nullptr);
    if (pid_ == 0) {
      setenv("HOME", home.c_str(), 1);
      setenv("TERM", "dumb", 1);
      execl(kShell.c_str(), kShell.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    seen_ = read_for(master_, std::chrono::milliseconds(5000), "> ");
  }
  ~Terminal() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status_, 0);
    }
    if (master_ >= 0) close(master_);
  }
  bool started() const { return pid_ > 0 && seen_.find("> ") != std::string::npos; }
  void type(const std::string& keys) { ASSERT_EQ(write(master_, keys.data(), keys.size()), static_cast<ssize_t>(keys.size())); }
  // What the terminal shows until `until` appears (or the time is up).
  std::string read_until(const std::string& until, int ms = 5000) {
    const std::string out = read_for(master_, std::chrono::milliseconds(ms), until);
    seen_ += out;
    return out;
  }
  std::string read_a_while(int ms) { return read_until({}, ms); }
  // Ctrl-C at the prompt, and what the terminal shows until the fresh prompt after it.
  std::string interrupt() {
    type("\x03");
    return read_until("^C\r\n> ");
  }
  const std::string& seen() const { return seen_; }
  // quit() and the exit status, or -1 if it did not leave within 5 s or was killed.
  int quit() {
    type("quit()\n");
    for (int i = 0; i < 500 && !exited_; ++i) {
      seen_ += read_for(master_, std::chrono::milliseconds(10));  // drain the terminal
      exited_ = waitpid(pid_, &status_, WNOHANG) == pid_;
      if (!exited_) usleep(10000);  // read_for returns at once once the terminal is closed
    }
    if (!exited_) return -1;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
  }

private:
  pid_t pid_ = -1;
  int master_ = -1;
  int status_ = 0;
  bool exited_ = false;
  std::string seen_;
};

TEST(Shell, TabCompletesEntityMembersOnATerminal) {
  Terminal term(::testing::TempDir());
  ASSERT_TRUE(term.started()) << term.seen();
  term.type("load_plugin('std'); sine = new('Sine', 'sine', {frequency = 7})\n");
  term.read_until("> ");
  term.type("sine.freq\t");  // Tab: completes to sine.frequency
  std::string out = term.read_a_while(500);
  term.type("\n");
  out += term.read_until("7.0");
  EXPECT_TRUE(shows(out, {
      "sine.frequency",  // the completed word, echoed
      "7.0"             // and its value
  }));
  EXPECT_EQ(term.quit(), 0) << "the shell did not leave on quit(): " << term.seen();
}

// Completion offers only what works where it is typed: an entity whose name is no Lua
// variable is reached as E.name (its bare name was offered, and `trace_run:close()`
// failed); plugin names inside load_plugin(" (none were offered).
TEST(Shell, CompletionOffersOnlyNamesThatWorkAndThePlugins) {
  const std::string dir = scratch_dir("complete");
  Terminal term(dir);
  ASSERT_TRUE(term.started()) << term.seen();
  term.type("load_plugin('std'); s = new('Sine', 's'); trace{s.out, file = '" + dir + "/run.csv'}\n");
  term.read_until("> ");
  term.type("trace_r\t");
  std::string bare = term.read_a_while(500);
  term.interrupt();  // Ctrl-C: the line is dropped
  term.type("E.trace_r\t");
  std::string through_e = term.read_a_while(500);
  term.interrupt();
  term.type("load_plugin(\"st\t");
  std::string plugin = term.read_a_while(500);
  term.interrupt();
  EXPECT_EQ(bare.find("trace_run"), std::string::npos) << bare;
  EXPECT_TRUE(shows(through_e, {"E.trace_run"}));
  EXPECT_TRUE(shows(plugin, {"load_plugin(\"std"}));
  EXPECT_EQ(term.quit(), 0) << term.seen();
}

// Ctrl-C at the prompt clears the half-typed line, as bash and python do: the shell
// neither dies (it died with status 130 on a fresh shell, and at the second Ctrl-C
// after a command) nor glues the dropped text to the next line.
TEST(Shell, CtrlCAtThePromptClearsTheLineAndNeverKillsTheShell) {
  Terminal term(scratch_dir("ctrlc"));
  ASSERT_TRUE(term.started()) << term.seen();
  term.type("print('glued");
  term.read_a_while(200);
  EXPECT_NE(term.interrupt().find("^C\r\n> "), std::string::npos) << term.seen();  // a fresh prompt
  term.interrupt();
  term.interrupt();  // a second and a third Ctrl-C at the prompt
  term.type("print('after')\n");
  const std::string after = term.read_until("after\r\n> ");
  EXPECT_NE(after.find("\r\nafter\r\n"), std::string::npos) << term.seen();
  EXPECT_EQ(after.find("glued"), std::string::npos) << after;
  // In a statement of several lines, Ctrl-C drops the whole statement.
  term.type("for i = 1, 2 do\n");
  term.read_until(">> ");
  term.interrupt();
  term.type("print('fresh')\n");
  const std::string fresh = term.read_until("fresh\r\n> ");
  EXPECT_NE(fresh.find("\r\nfresh\r\n"), std::string::npos) << term.seen();
  EXPECT_EQ(fresh.find("error"), std::string::npos) << fresh;
  EXPECT_EQ(term.quit(), 0) << term.seen();
}

// Ctrl-C during run{} stops the run after its tick and the shell goes on; the error
// carries what the run measured (it said only "interrupted").
TEST(Shell, CtrlCDuringARunStopsItAndKeepsItsStatistics) {
  Terminal term(scratch_dir("ctrlc_run"));
  ASSERT_TRUE(term.started()) << term.seen();
  term.type("load_plugin('std'); i = new('Integrator', 'i'); i.u = 1; sink(i.x)\n");
  term.read_until("> ");
  term.type("run{seconds = 1e5, progress = false}\n");
  term.read_a_while(500);
  term.type("\x03");
  const std::string out = term.read_until("> ");
  EXPECT_TRUE(shows(out, {
      "run interrupted at tick ",
      " of 1000000000 ticks: ",
      "tick compute mean"
  }));
  term.type("start{seconds = 1e5, realtime = false}; wait()\n");  // a background run waited for
  term.read_a_while(300);
  term.type("\x03");
  const std::string waited = term.read_until("> ");
  EXPECT_TRUE(shows(waited, {
      "run interrupted at tick ",
      "tick compute mean"
  }));
  term.type("print('ran', now() > 0)\n");
  EXPECT_NE(term.read_until("ran\ttrue").find("ran\ttrue"), std::string::npos) << term.seen();
  EXPECT_EQ(term.quit(), 0) << term.seen();
}

// The history file is created when missing (it was written only if it existed); a home
// that cannot hold it is a warning and the shell works.
TEST(Shell, TheHistoryFileIsCreatedWhenMissing) {
  const std::string home = scratch_dir("history");
  {
    Terminal term(home);
    ASSERT_TRUE(term.started()) << term.seen();
    term.type("print(40 + 2)\n");
    term.read_until("42");
    EXPECT_EQ(term.quit(), 0) << term.seen();
  }
  std::ifstream history(home + "/.sotvsa_history");
  std::string all((std::istreambuf_iterator<char>(history)), std::istreambuf_iterator<char>());
  EXPECT_NE(all.find("print(40 + 2)"), std::string::npos) << "history: '" << all << "'";
}

TEST(Shell, AnUnwritableHomeIsAWarningNotAFailure) {
  Terminal term("/nonexistent_home_for_sotvsa");
  ASSERT_TRUE(term.started()) << term.seen();
  EXPECT_NE(term.seen().find("cannot write /nonexistent_home_for_sotvsa/.sotvsa_history"), std::string::npos)
      << term.seen();
  term.type("print(6 * 7)\n");
  EXPECT_NE(term.read_until("42").find("42"), std::string::npos) << term.seen();
  EXPECT_EQ(term.quit(), 0) << term.seen();
}

}  // namespace
