// The 10 kHz base group's compute per tick in the live balance controller (issue 14):
// the joint stage (VsaMpcBank, VsaActuatorArray), the whole-body simulator and the
// measuring entities, as scripts/wholebody/live.lua runs them, without the whole-body
// and compliance stages (their rate groups run on another thread).
//
// One idea, as bench_jump_fast_tick's: the base group reads three things from outside it,
// the whole-body torques and the compliance stage's K* (through their boundaries) and the
// push on the waist (the Sequencer's). So balance.lua (compliance, 40 N push; its rate
// groups) is run once through the in-process shell, recording what the base group read at
// each tick; then a graph of the base group alone, settled as balance settles
// (hrp2.settle), is fed the recording and ticked: the same run bit for bit (checked on
// every tick's 30 actuator torques). Each tick is timed from the graph's tick hooks (its
// sinks, sample and commit).
//
// The benchmark's argument is the metrics' wiring: 1, hrp2.joint_stage's (one
// TorqueMetricsBank on the stacked signals); 0, the wiring it replaced (30 TorqueMetrics
// fed by 60 Selections and the bank's per-joint iterations_<i> and fault_<i>), rebuilt
// here as hrp2.joint_stage built it before. Both keep 10 s of samples, as live.lua's.
//
//   build/bench/bench_balance_base_tick --benchmark_repetitions=9
//     --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true
//
// Counters (per repetition; the aggregates give their median), each a spread over the
// steady ticks (the first 10 ms left out: mean_us, median_us, p99_us, p999_us, worst_us,
// worst_at_s, the simulated time of the worst; see replay_bench.hpp): of the tick's wall
// time, and with the prefix floor_ of each tick's least wall time over the repetitions of
// that argument so far (on a loaded machine, the estimate of the compute without what
// other processes took); identical (1: the replay was the recorded run bit for bit); load1.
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
#include <map>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

namespace {

using namespace sotvsa::bench;

using Eigen::VectorXd;

struct Recording {
  sotvsa::Tick start = -1;                          // the first tick the joint stage ran
  std::vector<VectorXd> tau_ref, K_ref, wrench, tau;  // per tick: what the base group read; vsa.tau
  bool ok = false;
};

struct RecordHooks {
  sotvsa::Graph* graph = nullptr;
  Recording* rec = nullptr;
  // The push as the simulator read it at tick t: a Sequencer's action is decided on tick
  // t's signals and seen from tick t + 1.
  static void before(void* self, sotvsa::Tick t) noexcept {
    auto& h = *static_cast<RecordHooks*>(self);
    if (h.rec->start < 0 && !h.graph->find("bank")) return;
    h.rec->wrench.push_back(std::get<VectorXd>(h.graph->signal("robot.wrench").value_at(t)));
  }
  static void after(void* self, sotvsa::Tick t) noexcept {
    auto& h = *static_cast<RecordHooks*>(self);
    if (h.rec->start < 0) {
      if (!h.graph->find("bank")) return;
      h.rec->start = t;
    }
    h.rec->tau_ref.push_back(cached(*h.graph, "sot_tau_to_base", "out"));
    h.rec->K_ref.push_back(cached(*h.graph, "compliance_K_to_base", "out"));
    h.rec->tau.push_back(cached(*h.graph, "vsa", "tau"));
  }
};

const Recording& recording() {
  static Recording rec;
  static bool done = false;
  if (done) return rec;
  done = true;
  std::filesystem::current_path(SOTVSA_SOURCE_DIR);
  sotvsa::Graph graph;
  sotvsa::LuaShell shell(graph);
  RecordHooks hooks{&graph, &rec};
  graph.set_tick_hooks({&RecordHooks::before, &RecordHooks::after, &hooks});
  const std::string out = (std::filesystem::temp_directory_path() / "bench_balance_base_tick").string();
  // live.lua's controller is hrp2.balance_controller's equality stage: balance.lua's old default
  rec.ok = shell.run_file("scripts/wholebody/balance.lua", {out, "1.0", "40", "stage=equality", "compliance"});
  graph.set_tick_hooks({});
  return rec;
}

const Recording* g_replaying = nullptr;

// What the base group read at each tick of the recording (held past its end).
class BalanceReplay final : public sotvsa::Entity {
 public:
  BalanceReplay(sotvsa::Graph& g, std::string name)
      : Entity(g, std::move(name), "BalanceReplay", "the recorded inputs of balance's base group, tick by tick") {
    for (auto* o : {&tau_, &K_, &wrench_}) o->set_time_dependent(true);
    tau_.set_shape({kJoints, 1});
    K_.set_shape({kJoints, 1});
    wrench_.set_shape({6, 1});
  }

 private:
  static std::size_t at(sotvsa::Tick t) {
    const Recording& r = *g_replaying;
    return static_cast<std::size_t>(std::clamp<sotvsa::Tick>(t - r.start, 0, static_cast<sotvsa::Tick>(r.tau.size()) - 1));
  }
  sotvsa::Output<VectorXd>& tau_ = add_output<VectorXd>("tau", "sot.tau as the base group read it",
      [](VectorXd& v, sotvsa::Tick t) { v = g_replaying->tau_ref[at(t)]; });
  sotvsa::Output<VectorXd>& K_ = add_output<VectorXd>("K", "compliance.K as the base group read it",
      [](VectorXd& v, sotvsa::Tick t) { v = g_replaying->K_ref[at(t)]; });
  sotvsa::Output<VectorXd>& wrench_ = add_output<VectorXd>("wrench", "the push on the waist",
      [](VectorXd& v, sotvsa::Tick t) { v = g_replaying->wrench[at(t)]; });
};

struct ReplayHooks {
  sotvsa::Graph* graph = nullptr;
  const Recording* rec = nullptr;
  std::vector<double> tick_us;  // reserved for the whole replay
  long mismatches = 0;
  double t0 = 0;
  static void before(void* self, sotvsa::Tick) noexcept { static_cast<ReplayHooks*>(self)->t0 = now_us(); }
  static void after(void* self, sotvsa::Tick t) noexcept {
    auto& h = *static_cast<ReplayHooks*>(self);
    h.tick_us.push_back(now_us() - h.t0);
    const VectorXd& tau = cached(*h.graph, "vsa", "tau");
    const VectorXd& want = h.rec->tau[static_cast<std::size_t>(t - h.rec->start)];
    count_mismatch(tau, want, t, h.rec->start, h.mismatches);
  }
};

// The metrics as hrp2.joint_stage wired them before TorqueMetricsBank (its code then).
const char* kPerJointMetrics = R"(
delete(stage.metrics_bank)
for a = 1, 30 do
  local i = a - 1
  local sel_ref = new("Selection", "tau_ref_" .. i, {start = i, length = 1})
  local sel_tau = new("Selection", "tau_" .. i, {start = i, length = 1})
  plug(replay.tau, sel_ref.u)
  plug(stage.vsa.tau, sel_tau.u)
  local m = new("TorqueMetrics", "metrics_" .. i, {capacity = math.floor(10.0 / dt()) + 10})
  plug(sel_ref.out, m.ref)
  plug(sel_tau.out, m.out)
  plug(stage.bank["iterations_" .. i], m.iterations)
  plug(stage.bank.solve_us, m.solve_us)
  plug(stage.bank["fault_" .. i], m.fault)
end
)";

std::map<int, std::vector<double>> g_floor;  // per argument: each tick's least time so far

void BM_BalanceBaseTick(benchmark::State& state) {
  static const bool registered = [] {
    sotvsa::EntityFactory::instance().add<BalanceReplay>("BalanceReplay", "balance's recorded base-group inputs");
    return true;
  }();
  (void)registered;
  const int bank_metrics = static_cast<int>(state.range(0));
  const Recording& rec = recording();
  if (!rec.ok) {
    state.SkipWithError("balance.lua failed (its error is above)");
    for (auto _ : state) {
    }
    return;
  }
  g_replaying = &rec;
  const auto ticks = static_cast<sotvsa::Tick>(rec.tau.size());
  TickSpread wall, floor_spread;
  long mismatches = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto graph = std::make_unique<sotvsa::Graph>();
    {
      sotvsa::LuaShell shell(*graph);
      std::string build = R"(
dt(1e-4)
local hrp2 = dofile("scripts/wholebody/hrp2.lua")
hrp2.load_plugins()
local robot = hrp2.settle{"r_sole", "l_sole", "chest", "waist"}
replay = new("BalanceReplay", "replay")
stage = hrp2.joint_stage(robot, replay.tau, 1.0, {metrics_window = 10.0})
plug(replay.K, stage.bank.K_ref)
plug(replay.wrench, robot.wrench)
)";
      if (!bank_metrics) build += kPerJointMetrics;
      if (!build_replay(state, shell, *graph, build, rec.start, "balance's")) return;
      ReplayHooks hooks;
      hooks.graph = graph.get();
      hooks.rec = &rec;
      hooks.tick_us.reserve(static_cast<std::size_t>(ticks));
      graph->set_tick_hooks({&ReplayHooks::before, &ReplayHooks::after, &hooks});
      state.ResumeTiming();
      graph->run(ticks);
      state.PauseTiming();
      graph->set_tick_hooks({});
      hooks.tick_us.erase(hooks.tick_us.begin(), hooks.tick_us.begin() + kWarmUp);
      wall = spread_of(hooks.tick_us, rec.start + kWarmUp);
      mismatches = hooks.mismatches;
      std::vector<double>& floor = g_floor[bank_metrics];
      lower_floor(floor, hooks.tick_us);
      floor_spread = spread_of(floor, rec.start + kWarmUp);
    }
    graph.reset();
    state.ResumeTiming();
  }
  set_run_counters(state, mismatches);
  set_counters(state, "", wall);
  set_counters(state, "floor_", floor_spread);
  state.SetLabel(std::string(bank_metrics ? "TorqueMetricsBank" : "30 TorqueMetrics + 60 Selections") +
                 (mismatches ? ": REPLAY DIFFERS" : ""));
}
BENCHMARK(BM_BalanceBaseTick)->ArgName("bank_metrics")->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
