// Signals: the typed, time-stamped values that connect entities.
//
// The one idea: an output signal caches its value together with the tick and a change
// serial, and recomputes only when something it depends on changed. Reading s(t):
//  - returns the cache at once when s was already checked at tick t in the current
//    graph epoch (the epoch advances on any rewiring or parameter change);
//  - otherwise refreshes its dependencies (the inputs of its entity that it declared, by
//    default all of them) and recomputes only if one of their serials advanced, if one
//    of its entity's parameters changed, if it was never computed, or if it is
//    time-dependent and t is a new tick (or a new period, for a rate-limited signal).
// Each signal is thus checked at most once per tick: the cost of a tick is linear in the
// number of signals, never a re-walk of every path. Within an epoch, a read walks the
// list of the checks its first read made (an evaluation plan, evaluation_plan.cpp)
// instead of recursing: the same computes, in the same order.
//
// A compute function writes into the existing value (`void(T& out, Tick t)`), so a
// steady-state tick allocates nothing. It reads only its entity's inputs, which is why
// "what it reads" and "what it depends on" are the same list. The sizes of those inputs
// are guaranteed (checked at plug time, or when an unchecked source's value changes);
// an entity's own code that reads an input outside a compute or sample() (a command)
// checks the size itself.
#pragma once

#include "sotvsa/kernel/value.hpp"

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <type_traits>
#include <vector>

namespace sotvsa {

class Entity;
class Graph;
class InputBase;
struct EvaluationPlan;  // signal.cpp

// Flatten a value into doubles; returns its full flat size (writes at most max).
inline Eigen::Index flatten_into(double v, double* out, Eigen::Index max) {
  if (max > 0) out[0] = v;
  return 1;
}
inline Eigen::Index flatten_into(std::int64_t v, double* out, Eigen::Index max) {
  return flatten_into(static_cast<double>(v), out, max);
}
inline Eigen::Index flatten_into(bool v, double* out, Eigen::Index max) { return flatten_into(v ? 1.0 : 0.0, out, max); }
template <class Derived>
Eigen::Index flatten_into(const Eigen::DenseBase<Derived>& m, double* out, Eigen::Index max) {
  const Eigen::Index n = m.size();
  const Eigen::Index k = n < max ? n : max;
  for (Eigen::Index i = 0; i < k; ++i) out[i] = m.derived().coeff(i % m.rows(), i / m.rows());
  return n;
}
inline Eigen::Index flatten_into(const std::string&, double*, Eigen::Index) { return 0; }

inline constexpr Tick kNever = std::numeric_limits<Tick>::min();
// Serials advance by this step; rate group i draws the residue i, so they never collide.
inline constexpr std::uint64_t kSerialStride = 64;

class SignalBase {
public:
  SignalBase(const SignalBase&) = delete;
  SignalBase& operator=(const SignalBase&) = delete;
  virtual ~SignalBase() = default;

  const std::string& name() const { return meta_->text->name; }
  Entity& entity() const { return *meta_->owner; }
  std::string path() const;  // "entity.signal"
  ValueType type() const { return meta_->type; }
  const std::string& doc() const { return meta_->text->doc; }

  // The shape promised at wiring time (-1: not fixed); plug() compares shapes.
  Shape shape() const { return meta_->shape; }
  // A new shape advances the graph's epoch (the run-time size checks are decided per epoch).
  void set_shape(Shape shape);
  std::string describe_type() const { return describe(meta_->type, meta_->shape); }  // "vector[36]"

  virtual bool is_input() const = 0;
  // The value at tick t, for the edges of the kernel (shell, commands). Allocates.
  virtual Value value_at(Tick t) = 0;
  // The value at tick t flattened into doubles (column-major), without allocating:
  // writes at most `max` doubles and returns how many the value has.
  virtual Eigen::Index write_flat(Tick t, double* out, Eigen::Index max) = 0;

protected:
  // What a signal is, read at the edges and when the wiring changes, never by a check: in
  // a block of its own, so that an Input is four words and two share a cache line
  // (InputBase). An input's block carries its constant too (InputBase::State).
  struct Text {
    std::string name, doc;
  };
  struct Meta {
    Meta(Entity& owner, std::string name, ValueType type, std::string doc);
    Entity* owner;
    std::unique_ptr<const Text> text;
    Shape shape;
    ValueType type;
  };
  // Owns nothing: the derived class that made the block (with its own extensions)
  // deletes it (OutputBase, Input<T>).
  explicit SignalBase(Meta* meta) : meta_(meta) {}
  Meta* meta_;
};

class OutputBase : public SignalBase {
public:
  // The shape of the value last computed (a run-time size check compares it).
  virtual Shape value_shape() const = 0;
  OutputBase(Entity& owner, std::string name, ValueType type, std::string doc);
  ~OutputBase() override;

  bool is_input() const final { return false; }

  // Bring the cached value up to date for tick t. The fast path is the cache hit.
  void refresh(Tick t) { refresh(t, epoch_->load(std::memory_order_relaxed)); }
  // The same with the graph's epoch in hand (an input of the same graph loads it without
  // going through this output first: one dependent load fewer on a compute's read).
  void refresh(Tick t, std::uint64_t epoch) {
    if (checked_tick_ == t && checked_epoch_ == epoch) return;
    refresh_read(t);
  }
  // A fresh graph-wide number each time the value is recomputed (drawn from one counter,
  // so two different values never share a serial); readers compare it with what they saw.
  std::uint64_t serial() const { return serial_; }
  Tick computed_tick() const { return computed_tick_; }
  bool ever_computed() const { return serial_valid_; }

  // A time-dependent signal recomputes at every new tick (generators, states, clocks).
  // Changing it invalidates the cache (downstream signals memoise whether they depend on
  // time, see refresh_slow).
  void set_time_dependent(bool yes);
  bool time_dependent() const { return time_dependent_; }
  // Period in ticks: the value is held between multiples of it (zero-order hold).
  void set_period(Tick period);
  Tick period() const { return period_; }

  // Narrow the dependencies to these inputs of the same entity (default: all inputs).
  // An empty list makes a source: a generator, or a state output read through a unit
  // delay (its value at t comes from inputs at t-1), which is how feedback is wired.
  // An output of a shared computation (Entity::add_output_of) takes the computation's
  // dependencies and time dependence: declaring its own is an error.
  void depends_on(std::vector<InputBase*> inputs);
  std::vector<InputBase*> dependencies() const;

  // Forget the cache: the next read recomputes. Advances the graph's epoch, so that
  // signals downstream check again too.
  void invalidate();
  // Whether this signal's value can change from one tick to the next without any wiring,
  // constant or parameter change: it is time-dependent or rated, or something upstream
  // is. Known for the current epoch once the signal has been read in it.
  bool time_sensitive() const { return time_sensitive_; }
  // Whether a read of it in the current epoch walks an evaluation plan
  // (evaluation_plan.cpp) rather than the recursion: for tests and introspection.
  bool has_plan() const;

protected:
  virtual void compute(Tick t) = 0;

private:
  friend class Entity;
  friend class Graph;
  friend struct EvaluationPlan;
  void refresh_read(Tick t);
  void refresh_slow(Tick t, const std::atomic<std::uint64_t>& graph_epoch);
  void run_plan(Tick t, std::uint64_t epoch);
  void build_plan(std::uint64_t epoch);
  void compute_profiled(Tick t);
  [[noreturn]] void throw_evaluation_loop() const;
  void resolve_default_dependencies();

  // What a check compares for a dependency, resolved once per epoch (wiring only changes
  // with the epoch): where its serial is, one load instead of a walk. A source's serial_,
  // or a constant's with bit 0 set: the recursion finds the source from it (source_of).
  // A dependency moved iff its serial is newer than this output's own: serials of a group
  // come from one increasing counter, and this output's was drawn after it read its
  // dependencies, so no serial seen is kept per dependency (which keeps the checks off
  // the hot line: docs/kernel.md). Where that cannot hold (a dependency of another
  // group's counter) every check computes (compute_every_check_).
  using SerialLink = std::uintptr_t;
  static std::uint64_t serial_at(SerialLink link) {
    return *reinterpret_cast<const std::uint64_t*>(link & ~SerialLink{1});
  }
  static OutputBase* source_of(SerialLink link);  // null: a constant
  // The links in dependency order: inline up to kInlineLinks.
  SerialLink* links() { return n_deps_ <= kInlineLinks ? inline_links_ : spilled_links_.data(); }
  const SerialLink* links() const { return n_deps_ <= kInlineLinks ? inline_links_ : spilled_links_.data(); }
  struct Dependency {
    InputBase* input = nullptr;
    OutputBase* source = nullptr;  // resolved per epoch; null for a constant
    bool check_shape = false;      // InputBase::size_checked_at_run_time, resolved per epoch
  };
  void resolve_sources();
  // Dependency i, whose serial moved, before the compute reads it: no entity reads past a
  // too-short vector (only where shape_checks_, i.e. some dependency needs it).
  void check_read_shape(std::size_t i) const;
  // The compute, called directly when the Output was built from a callable of known type
  // (one indirect call instead of a virtual call plus std::function's), else through the
  // virtual compute (invoke_virtual): one indirect call, no test.
  void run_compute(Tick t) { invoke_(*this, t); }
  static void invoke_virtual(OutputBase& self, Tick t) { self.compute(t); }
  // A compute and its bookkeeping (a new serial), at the tick te it computes for.
  void compute_at(Tick te) {
    if (*profiling_) compute_profiled(te);
    else run_compute(te);
    seen_param_serial_ = *param_serial_;
    computed_tick_ = te;
    serial_ = (*serial_counter_ += kSerialStride);
    serial_valid_ = true;
  }

  // Cold: read when the wiring changed (a new epoch), by the recursion, by a read from
  // outside a check, or never in a tick. A plan's walk reads none of it (it has its own
  // copy of the links and of the serial counter).
  Tick period_ = 1;
  std::vector<Dependency> deps_;
  // The links of more than kInlineLinks dependencies (sized when their count changed,
  // in resolve_sources: never in a tick after the first epoch).
  std::vector<SerialLink> spilled_links_;
  struct PlanDeleter {
    void operator()(EvaluationPlan* plan) const;  // evaluation_plan.cpp
  };
  std::unique_ptr<EvaluationPlan, PlanDeleter> plan_;  // its plan, when it is read as a root
  std::uint64_t plan_mark_ = 0;           // plan building: visited in build plan_mark_
  std::uint32_t plan_index_ = 0;          // plan building: its place in the plan
  bool deps_declared_ = false;
  // The shared computation this output copies a result of (Entity::add_output_of), whose
  // dependencies and time dependence it keeps (follow): null for any other output.
  OutputBase* shared_ = nullptr;
  // What the recursion (and a read from outside a check) reads besides the hot line, on
  // the line before it.
  alignas(64) const std::atomic<std::uint64_t>* epoch_;  // the graph's wiring/parameter epoch
  const bool* profiling_;                    // the graph's profiling switch
  const std::uint64_t* param_serial_;        // the entity's parameter serial
  std::uint64_t* serial_counter_;            // its group's serial counter (kSerialStride)
  std::uint64_t seen_param_serial_ = 0;      // the entity's parameter serial at the last compute
  static constexpr std::uint32_t kInlineLinks = 2;
  SerialLink inline_links_[kInlineLinks] = {};
  bool rated_ = false;                       // period_ > 1

  // Hot: what a check, its compute's bookkeeping and a reader touch, one cache line with
  // (Output<T>) the callable and a small value (cache lines are the cost of a tick at
  // depth, not instructions: docs/kernel.md).
  using Invoker = void (*)(OutputBase&, Tick);
  alignas(64) Tick checked_tick_ = kNever;
  std::uint64_t checked_epoch_ = 0;
  std::uint64_t serial_ = 0;
  Tick computed_tick_ = kNever;
  Invoker invoke_ = &OutputBase::invoke_virtual;
  std::uint16_t n_deps_ = 0;    // at most 65535 (resolve_sources)
  bool time_sensitive_ = true;  // until the first check proves otherwise
  bool serial_valid_ = false;   // false: never computed, invalidated or rewired
  bool evaluating_ = false;
  bool time_dependent_ = false;
  bool shape_checks_ = false;   // a dependency's size is checked at run time (per epoch)
  bool compute_every_check_ = false;  // a dependency's serials are of another counter (per epoch)

protected:
  // Where Output<T> puts its callable, then its value: the hot line's last 16 bytes.
  static constexpr std::size_t kHotBytes = 48;
  void set_invoker(Invoker invoke) { invoke_ = invoke; }
  static constexpr std::size_t hot_offset();
  // Make this output one of `shared`'s (same entity): its dependencies and time dependence
  // become shared's, now and whenever shared declares them again.
  void follow(OutputBase& shared);
  OutputBase& shared_computation() const { return *shared_; }

private:
  void take_declarations_of(const OutputBase& shared);
  void update_followers();
  void refuse_own_declaration(const char* what) const;
};

// The output whose serial_ a check links to (container_of: OutputBase is not standard
// layout, but GCC and Clang lay out its members at fixed offsets, which offsetof gives).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Winvalid-offsetof"
inline OutputBase* OutputBase::source_of(SerialLink link) {
  if (link & 1) return nullptr;
  return reinterpret_cast<OutputBase*>(link - offsetof(OutputBase, serial_));
}
constexpr std::size_t OutputBase::hot_offset() { return offsetof(OutputBase, checked_tick_); }
#pragma GCC diagnostic pop

namespace detail {
// Output<T>'s members on the hot line (Output::tail_).
template <class T, std::size_t kCallableBytes, bool kCallableFirst>
struct OutputTail {
  alignas(void*) unsigned char callable[kCallableBytes] = {};
  T value{};
};
template <class T, std::size_t kCallableBytes>
struct OutputTail<T, kCallableBytes, false> {
  T value{};
  alignas(void*) unsigned char callable[kCallableBytes] = {};
};
}  // namespace detail

// What Entity::add_output_of builds an output from: a copy of `member`, which the shared
// computation `shared` fills, taken after `shared` ran for the tick.
template <class M>
struct CopyOf {
  OutputBase& shared;
  const M& member;
};

template <class T>
class Output final : public OutputBase {
public:
  using ComputeFn = std::function<void(T&, Tick)>;

  Output(Entity& owner, std::string name, std::string doc, ComputeFn fn)
      : OutputBase(owner, std::move(name), TypeOf<T>::value, std::move(doc)), fn_(std::move(fn)) {
    check_layout();
  }
  // A callable of known type (a lambda, as add_output passes) is called directly: a small
  // trivially copyable one (a lambda capturing `this`) lives in the Output itself, next to
  // the value, so that a compute reaches its entity in one load; another is kept in the
  // std::function and called through a pointer to it.
  template <class Fn>
    requires(!std::is_same_v<std::decay_t<Fn>, ComputeFn> && std::is_invocable_v<std::decay_t<Fn>&, T&, Tick>)
  Output(Entity& owner, std::string name, std::string doc, Fn&& fn)
      : OutputBase(owner, std::move(name), TypeOf<T>::value, std::move(doc)) {
    check_layout();
    using F = std::decay_t<Fn>;
    if constexpr (kInline<F>) {
      ::new (static_cast<void*>(tail_.callable)) F(std::forward<Fn>(fn));  // trivially destructible
      set_invoker(&Output::invoke_inline<F>);
    } else {
      fn_ = std::forward<Fn>(fn);
      // fn_ never moves: Outputs are not copyable or movable.
      void* target = fn_.template target<F>();
      std::memcpy(tail_.callable, &target, sizeof target);
      if (target) set_invoker(&Output::invoke_direct<F>);
    }
  }

  // An output of a shared computation (Entity::add_output_of): the pointer to the member
  // lives where an inline callable would, so its compute is as direct as a lambda's.
  template <class M>
    requires std::is_assignable_v<T&, const M&>
  Output(Entity& owner, std::string name, std::string doc, CopyOf<M> copy)
      : OutputBase(owner, std::move(name), TypeOf<T>::value, std::move(doc)) {
    check_layout();
    const M* member = &copy.member;
    std::memcpy(tail_.callable, &member, sizeof member);
    follow(copy.shared);
    set_invoker(&Output::invoke_copy<M>);
  }

  const T& operator()(Tick t) {
    refresh(t);
    return tail_.value;
  }
  // The cached value without any check (for the entity that owns it).
  const T& cached() const { return tail_.value; }
  Shape value_shape() const override { return shape_of_value(tail_.value); }
  Value value_at(Tick t) override { return Value((*this)(t)); }
  Eigen::Index write_flat(Tick t, double* out, Eigen::Index max) override {
    return flatten_into((*this)(t), out, max);
  }

protected:
  // Only without an invoker (a ComputeFn given as such): an inline callable has one.
  void compute(Tick t) override { fn_(tail_.value, t); }

private:
  static constexpr std::size_t kCallableBytes = 8;
  template <class F>
  static constexpr bool kInline = std::is_trivially_copyable_v<F> && sizeof(F) <= kCallableBytes &&
                                  alignof(F) <= alignof(void*);
  template <class F>
  static void invoke_inline(OutputBase& base, Tick t) {
    auto& self = static_cast<Output&>(base);
    (*std::launder(reinterpret_cast<F*>(self.tail_.callable)))(self.tail_.value, t);
  }
  template <class M>
  static void invoke_copy(OutputBase& base, Tick t) {
    auto& self = static_cast<Output&>(base);
    const M* member;
    std::memcpy(&member, self.tail_.callable, sizeof member);
    self.shared_computation().refresh(t);
    self.tail_.value = *member;
  }
  template <class F>
  static void invoke_direct(OutputBase& base, Tick t) {
    auto& self = static_cast<Output&>(base);
    void* target;
    std::memcpy(&target, self.tail_.callable, sizeof target);
    (*static_cast<F*>(target))(self.tail_.value, t);
  }
  // The rest of OutputBase's hot line (16 bytes): the callable (inline, or a pointer to
  // the one in fn_) and a value of 8 bytes; a value of 16 (a vector) first, then the
  // callable on the next line: a value has more readers than computes.
  detail::OutputTail<T, kCallableBytes, (sizeof(T) <= 8)> tail_;
  ComputeFn fn_;
  static void check_layout() {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Winvalid-offsetof"
    static_assert(offsetof(Output, tail_) == hot_offset() + kHotBytes, "the callable and value on the hot line");
#pragma GCC diagnostic pop
  }
};

// Four words (the vtable, its block, the source and the graph's epoch), allocated from its
// graph's block of inputs (InputSlab) in creation order: two inputs share a cache line, so
// that a compute reading its entity's inputs touches half a line per input (a tick's lines
// at depth are its cost: docs/kernel.md). Everything else, the constant included, is in
// its block (State). An input is made only by Entity::add_input (new (graph) Input<T>).
class alignas(32) InputBase : public SignalBase {
public:
  bool is_input() const final { return true; }

  OutputBase* source() const { return source_; }
  bool plugged() const { return source_ != nullptr; }
  bool has_constant() const { return state().has_constant; }
  // An entity's default for this input (set_default): what unplugging restores.
  bool has_default() const { return state().has_default; }
  bool ready() const { return source_ != nullptr || state().has_constant; }

  // What a dependent output compares: the source's serial, or the constant's.
  std::uint64_t serial() const { return source_ ? source_->serial() : state().constant_serial; }
  void refresh(Tick t) {
    if (source_) source_->refresh(t, epoch_->load(std::memory_order_relaxed));
    else if (!state().has_constant) throw_unplugged();
  }

  // Set a constant from a dynamic value (type and size checked). Unplugs if plugged.
  virtual void set_constant(const Value& value) = 0;
  // The constant, or the source's value at t, as a dynamic value.
  Value value_at(Tick t) override = 0;

  [[noreturn]] void throw_unplugged() const;
  // Throws a kernel Error (what, where, what to do) if a plugged source's value does not
  // have this input's declared shape (called where size_checked_at_run_time()).
  void check_read_shape(Shape given) const;
  // For an entity that copes with a value of another size itself (e.g. as a fault that
  // keeps the graph running): the kernel then checks the declared shape only at plug
  // time, not when the value is read.
  void set_entity_checks_size(bool on) { state().entity_checks_size = on; }
  // Whether the source's values must be checked against the declared shape: plug()
  // could not (the source's size was not known), and the entity does not check itself.
  // The check runs where the source's value changes (OutputBase::refresh_slow for an
  // output's dependencies, Graph::tick_once for a stateful entity's inputs), not on reads.
  bool size_checked_at_run_time() const {
    return source_ && shape().known() && !state().entity_checks_size && !(source_->shape() == shape());
  }

  // From the graph's block of inputs only (Entity::add_input): a plain new does not compile.
  static void* operator new(std::size_t size, Graph& graph);
  static void operator delete(void* p, Graph& graph) noexcept;  // a constructor threw
  static void operator delete(void* p) noexcept;                // back to its graph's block

protected:
  friend class Graph;
  friend class OutputBase;  // resolves its dependencies' sources once per epoch
  // The cold part: what plugging, unplugging and constants change. Read by a compute only
  // for a constant (Input<T>::Typed's constant follows the flags).
  struct State : Meta {
    using Meta::Meta;
    bool has_constant = false;
    bool has_default = false;
    bool entity_checks_size = false;
    std::uint64_t constant_serial = 0;
  };
  explicit InputBase(State* state);
  State& state() const { return *static_cast<State*>(meta_); }
  // Graph::unplug: back to the default constant if the entity gave one, else unset.
  virtual void restore_default() = 0;
  OutputBase* source_ = nullptr;
  const std::atomic<std::uint64_t>* epoch_;  // the graph's (its source's, one load nearer)
  void bump_constant();
};

template <class T>
class Input final : public InputBase {
public:
  Input(Entity& owner, std::string name, std::string doc)
      : InputBase(new Typed(owner, std::move(name), TypeOf<T>::value, std::move(doc))) {
    static_assert(sizeof(Input) == sizeof(InputBase), "an Input is its base's four words (the slab's slot)");
  }
  ~Input() override { delete &typed(); }

  const T& operator()(Tick t) {
    if (source_) {
      auto* src = static_cast<Output<T>*>(source_);
      src->refresh(t, epoch_->load(std::memory_order_relaxed));
      return src->cached();
    }
    const Typed& s = typed();
    if (!s.has_constant) throw_unplugged();
    return s.constant;
  }

  void set_constant(const T& value) {
    check_constant_shape(shape_of_value(value));
    if (typed().constant_check) typed().constant_check(value);
    typed().constant = value;
    bump_constant();
  }
  // An entity's check of the constants a user sets (a stiffness within its actuator's
  // range): it throws an Error naming the input, the element, the value and the range.
  // Plugged values are the entity's to check when it reads them.
  void check_constants(std::function<void(const T&)> check) { typed().constant_check = std::move(check); }
  void set_constant(const Value& value) override;
  // The entity's default value for an optional input: the constant now unless the
  // input is plugged, and again whenever it is unplugged (an input without a default is
  // unset then and reads as an error). An entity that resizes the input sets it again.
  void set_default(const T& value) {
    check_constant_shape(shape_of_value(value));
    Typed& s = typed();
    s.default_value = value;
    s.has_default = true;
    if (!source_) {
      s.constant = value;
      bump_constant();
    }
  }
  Value value_at(Tick t) override { return Value((*this)(t)); }
  Eigen::Index write_flat(Tick t, double* out, Eigen::Index max) override {
    return flatten_into((*this)(t), out, max);
  }

private:
  // The constant after the flags a read tests (bytes 48 and 36 of the block). Aligning
  // the block to a line was measured and left out (docs/kernel.md).
  struct Typed : State {
    using State::State;
    T constant{};
    T default_value{};
    std::function<void(const T&)> constant_check;
  };
  Typed& typed() const { return *static_cast<Typed*>(meta_); }
  void check_constant_shape(Shape shape) const;
  void restore_default() override {
    if (!default_fits()) return;  // resized since (a stale default): unset rather than wrong
    typed().constant = typed().default_value;
    bump_constant();
  }
  bool default_fits() const;
};

// ---- implementation of the templates ------------------------------------------------

namespace detail {
void check_shape_for_constant(const SignalBase& input, Shape given);
[[noreturn]] void throw_constant_type(const SignalBase& input, const Value& value);
// int -> double and double-with-integral-value -> int are accepted; numbers -> vector[1].
bool convert_value(const Value& from, ValueType to, Value& out);
}  // namespace detail

template <class T>
void Input<T>::check_constant_shape(Shape shape) const {
  detail::check_shape_for_constant(*this, shape);
}

template <class T>
bool Input<T>::default_fits() const {
  // An empty vector or matrix is how an entity says "not given" (e.g. before its size is
  // known): it fits any declared size.
  const T& fallback = typed().default_value;
  if constexpr (requires(const T& v) { v.size(); }) {
    if (fallback.size() == 0) return true;
  }
  try {
    check_constant_shape(shape_of_value(fallback));
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

template <class T>
void Input<T>::set_constant(const Value& value) {
  Value converted;
  if (!detail::convert_value(value, TypeOf<T>::value, converted)) detail::throw_constant_type(*this, value);
  set_constant(std::get<T>(converted));
}

}  // namespace sotvsa
