// Graph: owns entities, the clock and the wiring, and runs the ticks.
//
// No singletons: a test can build several graphs side by side. Time is an integer tick
// at the base rate (dt seconds per tick, 1e-4 by default: 10 kHz).
//
// A tick t evaluates the registered sinks in registration order (the stack-of-tasks
// "periodic call"), then lets every stateful entity sample(t) and commit(t) (see
// entity.hpp). Wiring is checked when it is made: types, sizes, and cycles (the message
// holds the cycle's path).
//
// Threading: a graph is used by one thread at a time. While a background run is going
// (start()/stop(), for the shell in real time), other threads go through
// between_ticks(fn), which runs fn on the ticking thread between two ticks and waits.
// Rate groups (rate_group.hpp) may tick on threads of their own during a run; a
// between-ticks job then runs only when every group is idle (at the start of a tick
// that is a multiple of their periods, once their results are applied), so what it
// changes applies at each group's next tick.
#pragma once

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/rate_group.hpp"
#include "sotvsa/kernel/scheduler.hpp"

#include <atomic>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace sotvsa {

struct BetweenTicksJob;
class InputSlab;  // input_slab.hpp

class Graph {
public:
  explicit Graph(double dt = 1e-4);
  Graph(const Graph&) = delete;
  Graph& operator=(const Graph&) = delete;
  ~Graph();

  // ---- clock ------------------------------------------------------------------------
  double dt() const { return dt_; }
  void set_dt(double dt);
  Tick now() const { return now_; }
  double time() const { return static_cast<double>(now_) * dt_; }
  Tick ticks_for(double seconds) const;  // rounded to the nearest tick

  // ---- entities ---------------------------------------------------------------------
  // Create by class name through the shared factory (after load_plugin for plugin classes).
  Entity& create(const std::string& class_name, const std::string& name);
  // Create a C++ type directly: add<Sum>("s").
  template <class E, class... Args>
  E& add(const std::string& name, Args&&... args) {
    check_new_entity_name(name);
    auto e = std::make_unique<E>(*this, name, std::forward<Args>(args)...);
    E& ref = *e;
    adopt(std::move(e));
    return ref;
  }
  void remove(const std::string& name);
  Entity* find(const std::string& name) const;
  Entity& entity(const std::string& name) const;  // throws, listing the known names
  std::vector<Entity*> entities() const;          // in creation order
  std::size_t entity_count() const { return entities_.size(); }

  // "entity.signal" -> the signal (throws with what exists).
  SignalBase& signal(const std::string& path) const;

  // ---- wiring -----------------------------------------------------------------------
  void plug(SignalBase& from, SignalBase& to);
  void plug(const std::string& from, const std::string& to) { plug(signal(from), signal(to)); }
  // Unplug an input: it returns to its entity's default (Input::set_default) if it has
  // one, else it is unset and reading it is an error until plugged or set.
  void unplug(SignalBase& input);
  void set_constant(SignalBase& input, const Value& value);
  // plug() without its checks and without allocating, for an entity that made the checks
  // (types, sizes, no cycle, one rate group, not into a boundary: the groups' layout is
  // not prepared again) when the plug was declared and applies it inside a tick (a
  // Sequencer's entry action). Anything else calls plug().
  void plug_prechecked(OutputBase& from, InputBase& to) noexcept {
    to.source_ = &from;
    to.state().has_constant = false;
    touch();
  }
  // Any change that can invalidate cached "up to date" answers. Atomic: an entity of a
  // group ticking on its own thread may touch it (a spurious new epoch only makes the
  // next reads check again, it never changes a value).
  void touch() { epoch_.fetch_add(1, std::memory_order_relaxed); }
  const std::atomic<std::uint64_t>& epoch() const { return epoch_; }
  // The base group's change-serial counter (each group has its own; see RateGroup).
  std::uint64_t* serial_counter() { return &groups_.front()->serial_counter_; }
  // Serials advance by this step; group i draws the residue i, so they never collide.
  static constexpr std::uint64_t kSerialStride = sotvsa::kSerialStride;

  // ---- rate groups (rate_group.hpp) ------------------------------------------------------
  // The base group ("base", period 1) holds every entity not assigned to another one.
  RateGroup& add_group(const std::string& name, const GroupOptions& options);
  RateGroup& group(const std::string& name) const;  // throws, listing the groups
  RateGroup* find_group(const std::string& name) const;
  RateGroup& base_group() const { return *groups_.front(); }
  std::vector<RateGroup*> groups() const;  // base first, then in creation order
  // The group whose thread evaluates a signal (a boundary's output: its reading group;
  // its input: its writer's).
  RateGroup& group_of(const SignalBase& signal) const;
  // Move an entity into a group (not while running). Refused, naming the plug, if one of
  // its plugs would then cross groups without a boundary.
  void assign(Entity& entity, RateGroup& group);
  // A boundary entity (name: "<from entity>_<from signal>_to_<group>" unless given)
  // between an output and an input of two different groups, plugged in between. One
  // boundary per source and reading group: a second input of that group reading the
  // same source is plugged to the existing boundary.
  BoundaryBase& add_boundary(SignalBase& from, SignalBase& to, const std::string& name = "");
  // The same into a group without an input yet (a tracer of that group records it).
  BoundaryBase& add_boundary(SignalBase& from, RateGroup& reader, const std::string& name = "");
  // Assign entities to a group and replace every plug that then crosses groups by a
  // boundary (one per source and reading group); returns the boundaries it made.
  std::vector<BoundaryBase*> assign_with_boundaries(const std::vector<Entity*>& entities, RateGroup& group);
  // Hand work to a slow group's next tick (PostedWork, rate_group.hpp). From the run's
  // thread only: a base-group entity's sample() or commit(), or between runs. Work
  // already pending keeps its place and applies once (returns false then). Changing the
  // layout (assign) applies the pending work first.
  bool post(RateGroup& group, PostedWork& work);
  // Independent items of one entity's compute, shared with the run's helper threads
  // (work_share.hpp; RunOptions::helpers): the same values with or without them.
  WorkShare& work_share() { return work_share_; }

  // ---- ticking ----------------------------------------------------------------------
  void add_sink(SignalBase& signal);
  void remove_sink(SignalBase& signal);
  const std::vector<SignalBase*>& sinks() const { return sinks_; }

  // Check that everything a run will evaluate is wired, and let entities prepare.
  void prepare();
  // Run n ticks on this thread, as fast as possible or paced in real time.
  RunStats run(Tick n, const RunOptions& options = {});
  // One tick (as run(1) without the statistics).
  void step();

  // Background run (the shell's real-time mode). stop() waits for the thread.
  void start(Tick n, const RunOptions& options);
  void stop();
  // Ask the current run (foreground or background) to end after its current tick.
  // Only stores an atomic flag: safe from a signal handler (Ctrl-C in the shell).
  void request_stop() { stop_requested_.store(true); }
  bool running() const { return running_.load(); }
  // True inside a real-time run: consumers of full rings drop instead of waiting.
  bool realtime_run() const { return realtime_run_; }
  // Inside a real-time run, the deadlines it has missed so far (RunStats::deadline_misses),
  // for an entity that reports it while the run goes on (read on the ticking thread).
  std::uint64_t run_deadline_misses() const { return run_deadline_misses_; }
  RunStats last_run_stats() const;
  // Why the last background run stopped early on an error ("" if it did not): a tick
  // that throws ends the run, the graph stays usable.
  std::string last_run_error() const;
  // Run fn between two ticks of a background run and wait; run it now if not running.
  void between_ticks(const std::function<void()>& fn);

  // Instrumentation around every tick (count what a tick allocates, time it, watch it):
  // `before` and `after` run on the ticking thread just before and just after tick t
  // (`after` also when the tick throws), inside a run's timed compute. Plain noexcept
  // functions and a context pointer: unset hooks cost two predicted branches per tick.
  struct TickHooks {
    void (*before)(void* context, Tick t) noexcept = nullptr;
    void (*after)(void* context, Tick t) noexcept = nullptr;
    void* context = nullptr;
  };
  // Applied between two ticks (through between_ticks while a background run ticks).
  void set_tick_hooks(const TickHooks& hooks);

  // Evaluation plans (evaluation_plan.cpp), on by default: within an epoch, a read walks
  // the list of outputs it checks instead of recursing. Off, every read goes through the
  // recursive check (the reference the kernel tests compare with; the benchmarks' A/B).
  // Not while the graph runs.
  void set_evaluation_plans(bool on) {
    plans_ = on;
    touch();
  }
  bool evaluation_plans() const { return plans_; }

  // ---- introspection ----------------------------------------------------------------
  std::string to_dot() const;  // Graphviz: entities, plugs, dependencies inside entities
  void set_profiling(bool on) { profiling_ = on; }
  bool profiling() const { return profiling_; }
  std::string profile_report() const;
  void reset_profile();

private:
  static void disconnect(InputBase& input);
  friend class OutputBase;
  friend class InputBase;  // allocated from input_slab_
  void check_new_entity_name(const std::string& name) const;
  void adopt(std::unique_ptr<Entity> entity);
  void check_no_cycle(OutputBase& from, InputBase& to) const;
  void tick_once();
  void profile_state_call(Entity& e, Tick t, void (Entity::*call)(Tick));
  void check_stateful_input_sizes(RateGroup& group, Tick t);
  void refresh_sinks(RateGroup& group, Tick t);
  void update_state(RateGroup& group, Tick t);

  // rate groups (rate_groups.cpp)
  void layout_changed() { ++layout_serial_; }
  void prepare_groups();  // partition the sinks and stateful entities, check, prime
  void check_plug_groups(const OutputBase& from, const InputBase& to) const;
  void check_group_wiring() const;  // every plug, as check_plug_groups
  std::vector<BoundaryBase*> move_to_group(const std::vector<Entity*>& entities, RateGroup& group, bool cut);
  RateGroup& group_of_source(const OutputBase& out) const;  // a boundary: its reader
  RateGroup& group_of_input(const InputBase& in) const;     // a boundary: its writer
  void apply_due(Tick t);
  void dispatch(Tick t);
  void apply_posted(RateGroup& group, Tick k);
  void run_group_tick(RateGroup& group) noexcept;
  void group_thread(RateGroup& group) noexcept;
  void start_group_threads(const RunOptions& options, RunStats& stats);
  void stop_group_threads() noexcept;
  bool groups_idle() const;
  bool result_due(Tick t) const;  // a slow group's result reaches the base group at t
  void drain_between_ticks();
  void run_loop(Tick n, const RunOptions& options, const std::atomic<bool>* stop_flag, RunStats& stats);

  double dt_;
  Tick now_ = 0;
  std::atomic<std::uint64_t> epoch_{1};
  std::vector<std::unique_ptr<RateGroup>> groups_;  // [0]: the base group
  std::vector<RateGroup*> slow_groups_;              // the others, by increasing period
  std::uint64_t layout_serial_ = 1, layout_prepared_ = 0;
  bool groups_threaded_ = false;  // this run ticks the groups on their threads
  bool groups_wait_ = true;       // as fast as possible: wait for late results
  RunStats* run_stats_ = nullptr; // the running run's statistics (groups, reproducible)
  double drain_us_ = 0.0;         // between-ticks jobs run inside this tick (not compute)
  // Before the entities: their inputs live in it, so it goes after them.
  std::unique_ptr<InputSlab> input_slab_;
  std::vector<std::unique_ptr<Entity>> entities_;
  std::map<std::string, Entity*> by_name_;
  std::vector<SignalBase*> sinks_;
  std::vector<Entity*> stateful_;
  TickHooks tick_hooks_;

  bool realtime_run_ = false;
  std::uint64_t run_deadline_misses_ = 0;
  bool profiling_ = false;
  bool plans_ = true;
  // Exclusive-time bookkeeping while profiling, per thread (groups profile in parallel).
  static thread_local std::int64_t profile_child_ns_;

  // background run
  std::thread runner_;
  std::atomic<bool> running_{false};
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> pending_{false};
  mutable std::mutex jobs_mutex_;
  std::condition_variable jobs_done_;
  std::vector<BetweenTicksJob*> jobs_;
  RunStats last_stats_;
  std::string last_error_;
  WorkShare work_share_;  // last: its helpers stop before anything they could touch goes
};

}  // namespace sotvsa
