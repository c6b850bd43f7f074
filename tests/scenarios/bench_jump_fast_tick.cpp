// The 10 kHz group's compute per tick over the whole jump on VSAs, with and without the
// MPC bank's pass cap (VsaMpcBank.max_passes): the bounded fast tick of issue 14.
//
// One idea: the joint stage (VsaMpcBank, VsaActuatorArray, the WholeBodySimulator, the
// metrics, as hrp2.joint_stage builds it) has one input from
// the slow stages, the 1 kHz torque references. So the jump is run once as the script
// runs it (scripts/wholebody/jump.lua actuators=vsa, through the in-process shell, the
// cap passed to hrp2.joint_stage), recording those references tick by tick as the bank
// read them (through their boundary: the whole-body stage has its rate group); then a
// graph of the joint stage alone, settled as the jump settles (hrp2.settle), is fed the
// recording and ticked: the same run bit for bit (checked on every tick's 30 actuator
// torques), without the whole-body solves.
// Each tick is timed from the graph's tick hooks (its sinks, sample and commit); the
// bank's own share is its solve_us.
//
//   build/bench/bench_jump_fast_tick --benchmark_repetitions=5
//     --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true
//
// Second argument `takeoff`: 0 the script's default take-off, 1 the old switch (takeoff=switch
// constrained=0), recorded and replayed alike (issue 16 item 6's before and after).
// Counters (per repetition; the aggregates give their median), each a spread (mean_us,
// median_us, p99_us, p999_us, worst_us, worst_at_s: the simulated time of the worst; see
// replay_bench.hpp) with a prefix: "" the tick's wall time, cpu_ the ticking thread's CPU
// time (on a loaded machine, the compute without the time other processes took the core),
// bank_ the bank's solve_us (wall), floor_ each tick's least wall time over the floor_of
// repetitions run so far (the last repetition's is the estimate of the compute per tick
// on a loaded machine; its median is not); identical (1: the replay was the jump bit for
// bit);
// from the recorded jump with that cap: torque_rms [N m], v_lift [m/s], flight_ms,
// max_group_passes, max_group_rollouts (the most backward passes, rollouts of one bank
// tick), load1 (the load average).
#include "lua_shell.hpp"

#include <sotvsa/kernel/entity.hpp>
#include <sotvsa/kernel/factory.hpp>
#include <sotvsa/kernel/graph.hpp>

#include "replay_bench.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using namespace sotvsa::bench;

using Eigen::VectorXd;

struct Recording {
  sotvsa::Tick start = -1;                // the first tick the joint stage ran
  std::vector<VectorXd> tau_ref, tau;     // per tick: sot.tau (what the bank read), vsa.tau
  std::map<std::string, double> figures;  // jump.metrics.csv
  double max_group_passes = 0, max_group_rollouts = 0;
  bool ok = false;  // the script ran to its end (it checks the flight, the landing, faults)
};

// The Lua wrapper that hands `max_passes` to hrp2.joint_stage (jump.lua has no option
// for it): dofile of hrp2.lua returns the module with joint_stage wrapped.
std::string cap_wrapper(int cap) {
  return "local cap = " + std::to_string(cap) + R"(
local real_dofile = dofile
dofile = function(path, ...)
  local m = real_dofile(path, ...)
  if type(path) == "string" and path:match("wholebody/hrp2%.lua$") then
    local joint_stage = m.joint_stage
    m.joint_stage = function(robot, tau_ref, seconds, options)
      options = options or {}
      options.max_passes = cap
      return joint_stage(robot, tau_ref, seconds, options)
    end
  end
  return m
end)";
}

struct RecordHooks {
  sotvsa::Graph* graph = nullptr;
  Recording* rec = nullptr;
  static void before(void*, sotvsa::Tick) noexcept {}
  static void after(void* self, sotvsa::Tick t) noexcept {
    auto& h = *static_cast<RecordHooks*>(self);
    if (h.rec->start < 0) {
      if (!h.graph->find("bank")) return;
      h.rec->start = t;
    }
    // What the bank read: the whole-body torques through their boundary when the
    // whole-body stage has its rate group (jump.lua's default layout, groups=1), else sot.tau.
    const bool grouped = h.graph->find("sot_tau_to_base") != nullptr;
    h.rec->tau_ref.push_back(grouped ? cached(*h.graph, "sot_tau_to_base", "out") : cached(*h.graph, "sot", "tau"));
    h.rec->tau.push_back(cached(*h.graph, "vsa", "tau"));
    // Not read by the jump's graph: computed here (the tick's solve is done, cached).
    const auto passes = std::get<VectorXd>(h.graph->signal("bank.group_passes").value_at(t));
    const auto rollouts = std::get<VectorXd>(h.graph->signal("bank.group_rollouts").value_at(t));
    h.rec->max_group_passes = std::max(h.rec->max_group_passes, passes[0]);
    h.rec->max_group_rollouts = std::max(h.rec->max_group_rollouts, rollouts[0]);
  }
};

std::map<std::string, double> read_figures(const std::string& path) {
  std::map<std::string, double> figures;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string name, value;
    std::getline(row, name, ',');
    std::getline(row, value, ',');
    if (!value.empty()) figures[name] = std::strtod(value.c_str(), nullptr);
  }
  return figures;
}

// takeoff: 0 the script's default take-off (the unload and the blended release on the
// constrained stage), 1 the old switch (takeoff=switch constrained=0: the soles released
// in one tick on the equality-only stage), for the before/after of issue 16 item 6.
int key_of(int cap, int takeoff) { return 2 * cap + takeoff; }
const char* const kTakeoffArgs[2] = {"", "takeoff=switch constrained=0"};

const Recording& recording(int cap, int takeoff) {
  static std::map<int, Recording> recordings;
  const int key = key_of(cap, takeoff);
  if (auto it = recordings.find(key); it != recordings.end()) return it->second;
  std::filesystem::current_path(SOTVSA_SOURCE_DIR);
  Recording rec;
  sotvsa::Graph graph;
  sotvsa::LuaShell shell(graph);
  RecordHooks hooks{&graph, &rec};
  graph.set_tick_hooks({&RecordHooks::before, &RecordHooks::after, &hooks});
  const std::string out = (std::filesystem::temp_directory_path() /
                           ("bench_jump_fast_tick_" + std::to_string(cap) + "_" + std::to_string(takeoff))).string();
  // BENCH_JUMP_ARGS: more jump.lua options, space-separated (e.g. "hold=first_order"),
  // to measure what a variant of the jump costs per tick.
  std::vector<std::string> args{out, "actuators=vsa"};
  for (const char* more : {kTakeoffArgs[takeoff], static_cast<const char*>(std::getenv("BENCH_JUMP_ARGS"))}) {
    if (!more) continue;
    std::istringstream words(more);
    for (std::string w; words >> w;) args.push_back(w);
  }
  rec.ok = shell.run_chunk(cap_wrapper(cap)) && shell.run_file("scripts/wholebody/jump.lua", args);
  graph.set_tick_hooks({});
  rec.figures = read_figures(out + "/jump.metrics.csv");
  return recordings[key] = std::move(rec);
}

// BENCH_HELPERS=N: the replay shares the bank's lane groups with N helper threads, paced
// in real time at 10 kHz (the helpers are then woken ahead of the long ticks, as live):
// run thread on CPU 0 and helpers from CPU 1 at SCHED_FIFO 80 where the process may. The
// references then come through a boundary from a 1 kHz group, as the whole-body torques
// do live (so the ticks that apply a result are known): the replay computes each value
// g_replay_lead ticks ahead, at the group's tick, and it is seen 10 ticks later.
int g_replay_lead = 0;
sotvsa::RunOptions replay_options() {
  sotvsa::RunOptions o;
  if (const char* h = std::getenv("BENCH_HELPERS")) {
    o.helpers = std::atoi(h);
    o.realtime = true;
    o.cpu = 0;
    o.priority = 80;
    o.helper_cpu = 1;
    o.lock_memory = true;
    // The replay's group (a copy per tick) inline: never late, so the replay is exact.
    o.group_threads = sotvsa::RunOptions::GroupThreads::inline_;
  }
  return o;
}

// The recorded references, from the recording's first tick on (held past its end).
const Recording* g_replaying = nullptr;
// Per cap: each tick's least wall time over the repetitions so far, and their count.
std::map<int, std::vector<double>> g_floor;
std::map<int, int> g_repetitions;

class TorqueReplay final : public sotvsa::Entity {
 public:
  TorqueReplay(sotvsa::Graph& g, std::string name)
      : Entity(g, std::move(name), "TorqueReplay", "the recorded torque references of a jump, tick by tick") {
    out_.set_time_dependent(true);
    out_.set_shape({kJoints, 1});
  }

 private:
  sotvsa::Output<VectorXd>& out_ = add_output<VectorXd>("out", "tau_ref (30) recorded at this tick", [](VectorXd& v, sotvsa::Tick t) {
    const Recording& r = *g_replaying;
    const auto i = static_cast<std::size_t>(
        std::clamp<sotvsa::Tick>(t + g_replay_lead - r.start, 0, static_cast<sotvsa::Tick>(r.tau_ref.size()) - 1));
    v = r.tau_ref[i];
  });
};

struct ReplayHooks {
  sotvsa::Graph* graph = nullptr;
  const Recording* rec = nullptr;
  std::vector<double> tick_us, cpu_us, bank_us;  // reserved for the whole replay
  long mismatches = 0;
  double t0 = 0, c0 = 0;
  static void before(void* self, sotvsa::Tick) noexcept {
    auto& h = *static_cast<ReplayHooks*>(self);
    h.c0 = now_us(CLOCK_THREAD_CPUTIME_ID);
    h.t0 = now_us();
  }
  static void after(void* self, sotvsa::Tick t) noexcept {
    auto& h = *static_cast<ReplayHooks*>(self);
    const double us = now_us() - h.t0;
    h.cpu_us.push_back(now_us(CLOCK_THREAD_CPUTIME_ID) - h.c0);
    h.tick_us.push_back(us);
    const VectorXd& solve_us = cached(*h.graph, "bank", "solve_us");  // read by the metrics
    h.bank_us.push_back(solve_us.size() == 1 ? solve_us[0] : -1.0);
    const VectorXd& tau = cached(*h.graph, "vsa", "tau");
    const VectorXd& want = h.rec->tau[static_cast<std::size_t>(t - h.rec->start)];
    count_mismatch(tau, want, t, h.rec->start, h.mismatches);
  }
};


void BM_JumpJointStageTick(benchmark::State& state) {
  static const bool registered = [] {
    sotvsa::EntityFactory::instance().add<TorqueReplay>("TorqueReplay", "a jump's recorded torque references");
    return true;
  }();
  (void)registered;
  const int cap = static_cast<int>(state.range(0)), takeoff = static_cast<int>(state.range(1));
  const int key = key_of(cap, takeoff);
  g_replay_lead = std::getenv("BENCH_HELPERS") ? 10 : 0;
  const Recording& rec = recording(cap, takeoff);
  if (!rec.ok) {
    state.SkipWithError(("the jump with max_passes = " + std::to_string(cap) + " failed (its error is above)").c_str());
    for (auto _ : state) {
    }
    return;
  }
  g_replaying = &rec;
  const auto ticks = static_cast<sotvsa::Tick>(rec.tau.size());
  TickSpread wall, cpu, bank, floor_spread;
  long mismatches = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto graph = std::make_unique<sotvsa::Graph>();
    {
      sotvsa::LuaShell shell(*graph);
      const std::string build = R"(
dt(1e-4)
for _, p in ipairs{"std", "simulation", "dynamics", "sot", "compliance", "vsa"} do load_plugin(p) end
local hrp2 = dofile("scripts/wholebody/hrp2.lua")
local robot = hrp2.settle{"r_sole", "l_sole", "chest", "waist"}
local replay = new("TorqueReplay", "replay")  -- no period: jump.lua's phases switch mid-period
hrp2.joint_stage(robot, replay.out, 6.0, {max_passes = )" + std::to_string(cap) + "})" +
                                (g_replay_lead > 0 ? "\ngroup('wholebody', {period = 10, latency = 10}); assign(replay, 'wholebody', {boundaries = true})" : "");
      if (!build_replay(state, shell, *graph, build, rec.start, "the jump's")) return;
      // Through a boundary, as live: it holds the first recorded value until the group's
      // first result (the value 10 ticks ahead, computed at a group tick) arrives.
      for (sotvsa::Entity* e : graph->entities())
        if (auto* b = dynamic_cast<sotvsa::BoundaryBase*>(e)) b->set_initial(sotvsa::Value(rec.tau_ref[0]));
      ReplayHooks hooks;
      hooks.graph = graph.get();
      hooks.rec = &rec;
      hooks.tick_us.reserve(static_cast<std::size_t>(ticks));
      hooks.cpu_us.reserve(static_cast<std::size_t>(ticks));
      hooks.bank_us.reserve(static_cast<std::size_t>(ticks));
      graph->set_tick_hooks({&ReplayHooks::before, &ReplayHooks::after, &hooks});
      state.ResumeTiming();
      graph->run(ticks, replay_options());
      state.PauseTiming();
      graph->set_tick_hooks({});
      // The first ticks after the stage was built size its outputs (first computes):
      // left out, as the real-time tests leave them out.
      for (auto* v : {&hooks.tick_us, &hooks.cpu_us, &hooks.bank_us}) v->erase(v->begin(), v->begin() + kWarmUp);
      const sotvsa::Tick first = rec.start + kWarmUp;
      wall = spread_of(hooks.tick_us, first);
      cpu = spread_of(hooks.cpu_us, first);
      bank = spread_of(hooks.bank_us, first);
      mismatches = hooks.mismatches;
      std::vector<double>& floor = g_floor[key];
      lower_floor(floor, hooks.tick_us);
      floor_spread = spread_of(floor, first);
      ++g_repetitions[key];
      if (const char* dump = std::getenv("BENCH_DUMP")) {  // per-tick times, for a look at where
        std::ofstream f(std::string(dump) + "_" + std::to_string(cap) + "_" + std::to_string(takeoff) + ".csv");
        f << "time,wall_us,cpu_us,bank_us,floor_us\n";
        for (std::size_t i = 0; i < hooks.tick_us.size(); ++i)
          f << static_cast<double>(first + static_cast<sotvsa::Tick>(i)) * 1e-4 << ',' << hooks.tick_us[i] << ','
            << hooks.cpu_us[i] << ',' << hooks.bank_us[i] << ',' << floor[i] << '\n';
      }
    }
    graph.reset();
    state.ResumeTiming();
  }
  set_run_counters(state, mismatches);
  set_counters(state, "", wall);
  set_counters(state, "floor_", floor_spread);
  state.counters["floor_of"] = g_repetitions[key];
  set_counters(state, "cpu_", cpu);
  set_counters(state, "bank_", bank);
  state.counters["torque_rms"] = rec.figures.count("torque_rms") ? rec.figures.at("torque_rms") : -1;
  state.counters["v_lift"] = rec.figures.count("v_lift") ? rec.figures.at("v_lift") : -1;
  state.counters["flight_ms"] = rec.figures.count("flight_time") ? 1e3 * rec.figures.at("flight_time") : -1;
  state.counters["max_group_passes"] = rec.max_group_passes;
  state.counters["max_group_rollouts"] = rec.max_group_rollouts;
  state.counters["takeoff_ref_step"] = rec.figures.count("takeoff_ref_step_share") ? rec.figures.at("takeoff_ref_step_share") : -1;
  state.SetLabel("max_passes " + std::to_string(cap) + (takeoff ? ", the old switch" : "") +
                 (mismatches ? ": REPLAY DIFFERS" : ""));
}
// takeoff 1 (the old switch) beside 0 (the default) for the cap of the goldens (0) and the
// live one (2): with --benchmark_enable_random_interleaving=true, before and after
// interleaved in one run.
BENCHMARK(BM_JumpJointStageTick)->ArgNames({"max_passes", "takeoff"})
    ->Args({0, 0})->Args({0, 1})->Args({2, 0})->Args({2, 1})->Args({3, 0})->Args({4, 0})->Args({6, 0})
    ->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
