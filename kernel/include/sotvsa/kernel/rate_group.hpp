// Rate groups: entities that tick at a slower period, possibly on their own thread, and
// the boundaries through which values cross from one group into another.
//
// The rule that makes a run independent of timing. A group of period P and latency D
// (1 <= D <= P) computes its tick k (a multiple of P) from the values its boundaries
// handed it at k; what it computed is visible to the other groups from tick k + D on,
// held until its next result. The base group (every entity not assigned elsewhere)
// ticks every tick on the run's thread and drives the others. Its tick t:
//   1. apply: the results of the groups due at t (k + D <= t) reach their boundaries;
//   2. the base group's sinks at t;
//   3. dispatch: each group whose tick t is (t % P == 0) receives its inputs (base values
//      at t, other groups' applied results), takes the work posted for it (PostedWork),
//      and computes its tick, either at once on this thread (inline) or on its own thread
//      while the base goes on;
//   4. the base group's stateful entities sample(t) and commit(t).
// A group's tick reads only its own entities and its boundaries' received values, so
// inline and threaded runs give the same values bit for bit. As fast as possible, the
// base waits at k + D for a threaded group's result; paced, it never waits: a late group
// leaves its boundaries holding their last values, the overrun is counted, and the run is
// marked not reproducible.
//
//   auto& wb = graph.add_group("wholebody", {.period = 10, .latency = 10});
//   graph.assign(sot, wb);
//   graph.add_boundary(robot.q, sot.q);         // base -> wholebody: sampled at its tick
//   graph.add_boundary(sot.tau, mpc.tau_ref);   // wholebody -> base: visible at k + 10
//
// Plugging across groups without a boundary is refused when a run is prepared, with the
// boundary to add in the message. A boundary breaks a cycle like a unit delay does.
#pragma once

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/scheduler.hpp"

#include <atomic>
#include <exception>
#include <string>
#include <thread>
#include <vector>

namespace sotvsa {

class BoundaryBase;
class RateGroup;

// Work a base-group entity hands to a slower group's entities: a Sequencer's entry
// actions on the whole-body stage (a parameter, a command, a plug). Posted at base tick t
// (Graph::post), it is applied on the run's thread at the group's first tick k >= t that
// follows the post (step 3 above: after the group's inputs are received, before it
// computes), while the group is idle. So a group sees the change at the same tick in a
// fast, a threaded and a paced run: the rule that keeps the boundaries' determinism for
// parameters and commands too. (A paced group still busy at k skips it: the work waits
// for the next tick it computes, and the run is already marked not reproducible.)
class PostedWork {
public:
  PostedWork() = default;
  PostedWork(const PostedWork&) = delete;
  PostedWork& operator=(const PostedWork&) = delete;
  virtual ~PostedWork();  // withdrawn if still pending
  bool pending() const { return group_ != nullptr; }

protected:
  friend class Graph;
  // At the group's tick k, on the run's thread, the group idle. An error ends the run;
  // the works posted after it stay pending.
  virtual void apply(Tick k) = 0;

private:
  friend class RateGroup;
  RateGroup* group_ = nullptr;
  PostedWork* next_ = nullptr;
};

struct GroupOptions {
  Tick period = 1;    // in base ticks; its ticks are the multiples of it
  Tick latency = 0;   // base ticks from a tick to its result's use; 0: the period
  int cpu = -1;       // paced runs: pin the group's thread to this CPU (-1: any)
  int priority = 0;   // paced runs: SCHED_FIFO priority of its thread (0: not real time)
  // Paced runs: after this many late results in a row the group's boundaries into the
  // base group output their safe values (0: never; hold the last value).
  int max_overruns = 0;
};

class RateGroup {
public:
  RateGroup(std::string name, const GroupOptions& options, int index);
  RateGroup(const RateGroup&) = delete;
  RateGroup& operator=(const RateGroup&) = delete;
  ~RateGroup();

  const std::string& name() const { return name_; }
  Tick period() const { return options_.period; }
  Tick latency() const { return options_.latency; }
  const GroupOptions& options() const { return options_; }
  bool is_base() const { return index_ == 0; }
  // In safe mode (paced: max_overruns late results in a row), until a result is on time.
  bool safe_mode() const { return safe_mode_; }

private:
  friend class Graph;
  friend class PostedWork;
  enum State : int { kIdle = 0, kRequested = 1, kDone = 2, kQuit = 3 };

  std::string name_;
  GroupOptions options_;
  int index_;
  // Change serials of this group's signals: disjoint residues, so that two groups that
  // compute at once never share a counter nor a serial (Graph::kSerialStride).
  std::uint64_t serial_counter_;

  // What a run ticks, rebuilt when a run is prepared (Graph::prepare_groups).
  std::vector<SignalBase*> sinks_;
  std::vector<Entity*> stateful_;
  std::vector<InputBase*> size_checks_;   // stateful inputs plug() could not check
  std::uint64_t size_checks_epoch_ = 0;   // the epoch size_checks_ was listed in
  std::vector<BoundaryBase*> incoming_;   // boundaries this group reads
  std::vector<BoundaryBase*> outgoing_;   // boundaries this group writes

  // The job protocol between the base (run) thread and the group's thread: idle ->
  // requested (inputs received, job_tick_ set) -> done (result staged) -> idle (applied).
  std::atomic<int> state_{kIdle};
  Tick job_tick_ = kNever;
  bool job_late_ = false;        // its result was not there at job_tick_ + latency
  std::exception_ptr job_error_;
  double job_us_ = 0.0;          // the job's compute, written by whoever ran it
  double wake_us_ = -1.0;        // threaded: dispatch to start (-1: inline)
  std::int64_t dispatched_ns_ = 0;  // steady clock at dispatch (threaded)
  int late_in_a_row_ = 0;
  bool safe_mode_ = false;
  std::thread thread_;  // started by the first threaded run, parked between runs
  GroupStats* stats_ = nullptr;  // the running run's entry

  // Work posted for its next tick, in posting order (an intrusive list: no allocation).
  PostedWork* posted_first_ = nullptr;
  PostedWork* posted_last_ = nullptr;
  void withdraw(PostedWork& work);
};

// A typed boundary: its input belongs to the writing group, its output to the reading one.
// Created by Graph::add_boundary, which plugs it between the two signals.
class BoundaryBase : public Entity {
public:
  BoundaryBase(Graph& graph, std::string name, std::string doc);

  InputBase& input() const { return *input_; }
  OutputBase& output() const { return *output_; }
  // The groups it joins, known once a run was prepared.
  RateGroup* writer() const { return writer_; }
  RateGroup* reader() const { return reader_; }
  // What the reading group gets in safe mode: the signal plugged into its input
  // `fallback` (of the reading group: a joint PD in the base group), else the value given
  // to set_safe(value), else the last value held.
  virtual void set_safe(const Value& value) = 0;
  virtual bool has_safe() const = 0;
  InputBase& fallback() const { return *fallback_; }
  // Its value until the first result: by default its writer's value when a run is first
  // prepared; an algebraic loop through boundaries needs one given here.
  virtual void set_initial(const Value& value) = 0;
  // Forget the received values: the next run starts from the writer's value then.
  void reprime() { primed_ = false; }

protected:
  friend class Graph;
  // writer's thread, at the end of its tick k: staged = input(k)
  virtual void capture(Tick t) = 0;
  // run thread, writer idle: relay = staged (the result visible from now on)
  virtual void relay() = 0;
  // run thread, reader idle: held = relay (safe: held = the safe value)
  virtual void receive(bool safe) = 0;
  // before a run, one thread: staged = relay = held = input(t)
  virtual void prime(Tick t) = 0;
  InputBase* input_ = nullptr;    // set by Boundary<T>
  OutputBase* output_ = nullptr;
  InputBase* fallback_ = nullptr;
  RateGroup* reading_group_ = nullptr;  // given when made (Graph::add_boundary)
  bool primed_ = false;
  bool priming_ = false;
  RateGroup* writer_ = nullptr;
  RateGroup* reader_ = nullptr;
};

template <class T>
class Boundary final : public BoundaryBase {
public:
  Boundary(Graph& graph, std::string name)
      : BoundaryBase(graph, std::move(name), "carries a value from one rate group into another") {
    input_ = &in_;
    output_ = &out_;
    fallback_ = &fallback_in_;
    // Its output reads no input of the writer's group (it is a source in the reader's);
    // the fallback, of the reader's group, is computed with it every tick, so that it is
    // ready (and its state warm) the tick safe mode begins.
    fallback_in_.set_default(T{});  // unplugged: not read
    out_.depends_on({&fallback_in_});
    out_.set_time_dependent(true);
    add_command("set_safe", "the value the reading group gets in safe mode (group option max_overruns)",
                {{"value", TypeOf<T>::value, "the safe value, of the carried type and size"}},
                [this](const std::vector<Value>& args) -> std::optional<Value> {
                  set_safe(args[0]);
                  return std::nullopt;
                });
    add_command("set_initial", "its value until the writer's first result (default: the writer's value then)",
                {{"value", TypeOf<T>::value, "the initial value, of the carried type and size"}},
                [this](const std::vector<Value>& args) -> std::optional<Value> {
                  set_initial(args[0]);
                  return std::nullopt;
                });
  }
  void set_safe(const Value& value) override;
  bool has_safe() const override { return has_safe_ || fallback_in_.source(); }
  void set_initial(const Value& value) override;

private:
  void capture(Tick t) override { staged_ = in_(t); }
  void relay() override { relay_ = staged_; }
  void receive(bool safe) override {
    falling_back_ = safe && fallback_in_.source();
    held_ = safe && has_safe_ && !falling_back_ ? safe_ : relay_;
  }
  void prime(Tick t) override;

  Input<T>& in_ = add_input<T>("in", "the writer group's value");
  Input<T>& fallback_in_ = add_input<T>("fallback", "what the reader gets in safe mode, of the reader's group "
                                                    "(unplugged: the set_safe value, else the last value held)");
  Output<T>& out_ = add_output<T>("out", "the value as the reader group sees it (held between results)",
                                  [this](T& y, Tick t) {
                                    if (!primed_) prime(t);
                                    if (falling_back_) y = fallback_in_(t);
                                    else y = held_;
                                  });
  T staged_{}, relay_{}, held_{}, safe_{};
  bool has_safe_ = false;
  bool falling_back_ = false;  // safe mode on the fallback signal
};

namespace detail {
[[noreturn]] void throw_boundary_priming_loop(const BoundaryBase& b);
// the safe or initial value is not of the carried type
[[noreturn]] void throw_boundary_safe_type(const BoundaryBase& b, const Value& v);
}  // namespace detail

template <class T>
void Boundary<T>::prime(Tick t) {
  if (priming_) detail::throw_boundary_priming_loop(*this);
  priming_ = true;
  try {
    const T& v = in_(t);
    staged_ = v;
    relay_ = v;
    held_ = v;
  } catch (...) {
    priming_ = false;
    throw;
  }
  priming_ = false;
  primed_ = true;
}

template <class T>
void Boundary<T>::set_initial(const Value& value) {
  Value converted;
  if (!detail::convert_value(value, TypeOf<T>::value, converted)) detail::throw_boundary_safe_type(*this, value);
  staged_ = relay_ = held_ = std::get<T>(converted);
  primed_ = true;
  out_.invalidate();
}

template <class T>
void Boundary<T>::set_safe(const Value& value) {
  Value converted;
  if (!detail::convert_value(value, TypeOf<T>::value, converted)) detail::throw_boundary_safe_type(*this, value);
  safe_ = std::get<T>(converted);
  has_safe_ = true;
}

}  // namespace sotvsa
