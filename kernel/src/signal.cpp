#include "sotvsa/kernel/signal.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/error.hpp"
#include "sotvsa/kernel/graph.hpp"

#include "input_slab.hpp"

#include <chrono>

namespace sotvsa {

SignalBase::Meta::Meta(Entity& owner, std::string name, ValueType type, std::string doc)
    : owner(&owner), text(new Text{std::move(name), std::move(doc)}), type(type) {
  if (type == ValueType::Double || type == ValueType::Int || type == ValueType::Bool) shape = {1, 1};
}

std::string SignalBase::path() const { return meta_->owner->name() + "." + meta_->text->name; }

// ---- outputs ----------------------------------------------------------------------------

OutputBase::OutputBase(Entity& owner, std::string name, ValueType type, std::string doc)
    : SignalBase(new Meta(owner, std::move(name), type, std::move(doc))),
      epoch_(&owner.graph().epoch()),
      profiling_(&owner.graph().profiling_),
      param_serial_(&owner.parameter_serial()),
      serial_counter_(owner.graph().serial_counter()) {
  // The layout a tick relies on (signal.hpp): a check, its compute and a reader touch
  // one line, the first kHotBytes of it here and (Output<T>) the callable and value after.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Winvalid-offsetof"
  static_assert(offsetof(OutputBase, checked_tick_) % 64 == 0);
  static_assert(offsetof(OutputBase, compute_every_check_) < offsetof(OutputBase, checked_tick_) + kHotBytes);
#pragma GCC diagnostic pop
}

OutputBase::~OutputBase() { delete meta_; }

void SignalBase::set_shape(Shape shape) {
  if (shape == meta_->shape) return;
  meta_->shape = shape;
  entity().graph().touch();
}

void OutputBase::set_period(Tick period) {
  if (period < 1)
    throw Error("period must be at least 1 tick, got " + std::to_string(period), path(),
                "a period is the number of base ticks between two updates");
  period_ = period;
  rated_ = period > 1;
  invalidate();
}

void OutputBase::set_time_dependent(bool yes) {
  if (shared_) refuse_own_declaration("time dependence");
  time_dependent_ = yes;
  invalidate();
  update_followers();
}

void OutputBase::depends_on(std::vector<InputBase*> inputs) {
  if (shared_) refuse_own_declaration("dependencies");
  deps_.clear();
  for (InputBase* in : inputs) {
    if (&in->entity() != &entity())
      throw Error("an output can depend only on inputs of its own entity, not on " + in->path(), path());
    deps_.push_back({.input = in});
  }
  deps_declared_ = true;
  invalidate();
  update_followers();
}

void OutputBase::follow(OutputBase& shared) {
  if (&shared.entity() != &entity())
    throw Error("an output can copy a result only of its own entity's shared computation, not of " + shared.path(),
                path(), "add the shared computation to this entity");
  shared_ = &shared;
  take_declarations_of(shared);
}

// What the output's value is a function of is what its shared computation's is: the
// same inputs (unlike a default output, not every input of the entity) and the same time
// dependence, so that it recomputes exactly when the computation may have.
void OutputBase::take_declarations_of(const OutputBase& shared) {
  deps_.clear();  // capacity kept: a later declaration of as many allocates nothing
  for (const auto& d : shared.deps_) deps_.push_back({.input = d.input});
  deps_declared_ = shared.deps_declared_;
  time_dependent_ = shared.time_dependent_;
  invalidate();
}

void OutputBase::update_followers() {
  for (const auto& s : entity().signals()) {
    if (s->is_input()) continue;
    auto& out = static_cast<OutputBase&>(*s);
    if (out.shared_ == this) out.take_declarations_of(*this);
  }
}

void OutputBase::refuse_own_declaration(const char* what) const {
  throw Error(path() + " copies a result of " + shared_->path() + " and takes its " + what, path(),
              "declare them on " + shared_->path());
}

std::vector<InputBase*> OutputBase::dependencies() const {
  std::vector<InputBase*> out;
  out.reserve(deps_.size());
  for (const auto& d : deps_) out.push_back(d.input);
  return out;
}

void OutputBase::resolve_default_dependencies() {
  if (deps_declared_) return;
  deps_.clear();
  for (const auto& s : entity().signals())
    if (s->is_input()) deps_.push_back({.input = static_cast<InputBase*>(s.get())});
}

void OutputBase::invalidate() {
  serial_valid_ = false;
  checked_tick_ = kNever;
  entity().graph().touch();
}

void OutputBase::resolve_sources() {
  if (deps_.size() > std::numeric_limits<decltype(n_deps_)>::max())
    throw Error("an output can depend on at most 65535 inputs, " + path() + " depends on " +
                    std::to_string(deps_.size()),
                path(), "group the inputs into vectors");
  const auto n = static_cast<decltype(n_deps_)>(deps_.size());
  if (n != n_deps_) {
    // The dependencies were declared again (configuration): new links, and a compute at
    // the next check.
    if (n > kInlineLinks) spilled_links_.assign(n, 0);
    else spilled_links_.clear();
    for (auto& l : inline_links_) l = 0;
    n_deps_ = n;
    serial_valid_ = false;
  }
  SerialLink* const links = this->links();
  shape_checks_ = false;
  compute_every_check_ = false;
  for (std::size_t i = 0; i < n; ++i) {
    Dependency& d = deps_[i];
    InputBase* in = d.input;
    SerialLink link;
    const std::uint64_t* counter;
    if (in->source_) {
      d.source = in->source_;
      link = reinterpret_cast<SerialLink>(&in->source_->serial_);
      counter = in->source_->serial_counter_;
      d.check_shape = in->size_checked_at_run_time();
    } else if (in->state().has_constant) {
      d.check_shape = false;
      d.source = nullptr;
      link = reinterpret_cast<SerialLink>(&in->state().constant_serial) | 1;
      counter = in->entity().serial_counter_;
    } else {
      in->throw_unplugged();
    }
    // Another source may have computed before this output did (a serial older than its
    // own, which the check would not see as moved): compute at the next check.
    if (links[i] != link) {
      links[i] = link;
      serial_valid_ = false;
    }
    compute_every_check_ |= counter != serial_counter_;
    shape_checks_ |= d.check_shape;
  }
}

void OutputBase::check_read_shape(std::size_t i) const {
  const Dependency& d = deps_[i];
  if (d.check_shape) d.input->check_read_shape(d.source->value_shape());
}

// The recursive check of refresh(t) (evaluation_plan.cpp walks a plan instead when it
// can), taken once per signal per tick (or per epoch). In order:
//  1. nothing upstream depends on time and nothing was rewired, set or invalidated since
//     this signal was last checked (same epoch): the value cannot have changed, and the
//     check is O(1), without visiting the dependencies (the "unchanged" tick);
//  2. a rated signal inside a period already computed holds its value;
//  3. otherwise refresh the dependencies at te and recompute if a serial moved.
// Within one epoch the wiring, the parameters and every signal's time sensitivity are
// fixed, so a check in the same epoch as the last one skips re-deriving them: that is the
// hot path of a tick where time-dependent sources changed. `graph_epoch` is the graph's
// (the caller's, which saves a load from this output's cold part); a compute may move it.
void OutputBase::refresh_slow(Tick t, const std::atomic<std::uint64_t>& graph_epoch) {
  if (evaluating_) throw_evaluation_loop();
  const std::uint64_t epoch = graph_epoch.load(std::memory_order_relaxed);
  const bool same_epoch = checked_epoch_ == epoch;
  if (same_epoch && !time_sensitive_ && serial_valid_) {
    checked_tick_ = t;
    return;
  }
  const Tick te = rated_ ? t - ((t % period_) + period_) % period_ : t;
  // Entity::touch_parameters() advances the epoch too: parameters only move with it.
  const bool params_moved = !same_epoch && seen_param_serial_ != *param_serial_;

  // Zero-order hold: inside a period that was already computed, keep the value.
  if (rated_ && serial_valid_ && computed_tick_ == te && !params_moved) {
    time_sensitive_ = true;
    checked_tick_ = t;
    // After a rewiring the held value stands until the period ends, but the sources are
    // not resolved yet: leave the epoch unchecked, so that the next compute resolves them
    // (it would otherwise read the old sources' serials, possibly of a deleted entity).
    if (same_epoch) checked_epoch_ = epoch;
    return;
  }

  if (!same_epoch) resolve_sources();
  evaluating_ = true;
  bool need = !serial_valid_ || params_moved || (time_dependent_ && computed_tick_ != te);
  try {
    // One pass over the dependencies. Invariants: after it, every source has been checked
    // at te in this epoch; need says whether one moved since this output's compute; a
    // source whose size plug() could not check has been checked wherever its value moved
    // (and once per epoch, when the input's declared shape may be what changed); and, in
    // a new epoch, time_sensitive_ says whether anything upstream depends on time.
    bool sensitive = time_dependent_ || rated_;
    need |= compute_every_check_;
    // Held in registers across the sources' checks (which the compiler cannot see through).
    const bool shape_checks = shape_checks_;
    const std::uint64_t own = serial_;
    const SerialLink* const links = this->links();
    for (std::size_t i = 0, n = n_deps_; i < n; ++i) {
      // refresh(te) inlined with the epoch in hand: a source is in the same graph
      // (Graph::plug checks it), so it shares this epoch.
      if (OutputBase* src = source_of(links[i])) {
        if (src->checked_tick_ != te || src->checked_epoch_ != epoch) src->refresh_slow(te, graph_epoch);
        sensitive |= src->time_sensitive_;
      }
      // Newer than this output's serial: computed (or set) after this output's compute.
      const bool moved = serial_at(links[i]) > own;
      // Before the compute reads it: no entity reads past a too-short vector.
      if (shape_checks && (moved || !same_epoch)) [[unlikely]] check_read_shape(i);
      need |= moved;
    }
    if (!same_epoch) time_sensitive_ = sensitive;  // trusted only once checked_epoch_ is this epoch
    if (need) compute_at(te);
  } catch (...) {
    evaluating_ = false;
    serial_valid_ = false;  // the value may be of older dependencies: recompute next time
    throw;
  }
  evaluating_ = false;
  checked_tick_ = t;
  checked_epoch_ = epoch;
}

// Exclusive time: what the nested computes (charged to their own entities) took is
// taken out of this one. Out of line, so the unprofiled path keeps a small frame.
void OutputBase::compute_profiled(Tick t) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const std::int64_t saved_child = Graph::profile_child_ns_;
  Graph::profile_child_ns_ = 0;
  run_compute(t);
  const std::int64_t elapsed = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count();
  entity().profile_ns_ += elapsed - Graph::profile_child_ns_;
  entity().profile_computes_ += 1;
  Graph::profile_child_ns_ = saved_child + elapsed;
}

void OutputBase::throw_evaluation_loop() const {
  throw Error("evaluation loop: " + path() + " was read again while it was being computed", path(),
              "a compute function must not read its own entity's outputs through the graph; "
              "break feedback with a unit delay (a stateful entity)");
}

// ---- inputs -----------------------------------------------------------------------------

InputBase::InputBase(State* state) : SignalBase(state), epoch_(&state->owner->graph().epoch()) {
  // Four words, two to a cache line in the graph's block of inputs (input_slab.hpp).
  static_assert(sizeof(InputBase) == InputSlab::kSlotBytes && alignof(InputBase) == InputSlab::kSlotBytes);
}

void* InputBase::operator new(std::size_t size, Graph& graph) { return graph.input_slab_->allocate(size); }
void InputBase::operator delete(void* p, Graph&) noexcept { InputSlab::release(p); }
void InputBase::operator delete(void* p) noexcept { InputSlab::release(p); }

void InputBase::throw_unplugged() const {
  throw Error("input " + path() + " (" + describe_type() + ") is neither plugged nor set to a constant", path(),
              "plug an output into it, e.g. plug(other.out, " + path() + "), or set a constant, e.g. " + path() +
                  " = value");
}

void InputBase::bump_constant() {
  source_ = nullptr;
  State& s = state();
  s.has_constant = true;
  s.constant_serial = (*entity().serial_counter_ += Graph::kSerialStride);
  entity().graph().touch();
}

void InputBase::check_read_shape(Shape given) const {
  const Shape want = shape();
  const bool fits = (want.rows < 0 || given.rows == want.rows) && (want.cols < 0 || given.cols == want.cols);
  if (fits) return;
  throw Error(source_->path() + " gives a " + describe(type(), given) + " but " + path() + " needs a " +
                  describe_type(),
              path(), "plug a source of the declared size (a Selection entity takes a part of a vector)");
}

namespace detail {

void check_shape_for_constant(const SignalBase& input, Shape given) {
  const Shape want = input.shape();
  if (want.known() && given.known() && !(want == given))
    throw Error("cannot set " + input.path() + " (" + input.describe_type() + ") to a " +
                    describe(input.type(), given),
                input.path(), "give a value of the declared size");
}

void throw_constant_type(const SignalBase& input, const Value& value) {
  throw Error("cannot set " + input.path() + " (" + input.describe_type() + ") to " +
                  (type_of(value) == ValueType::Int ? "an " : "a ") + describe(type_of(value), shape_of(value)) +
                  " value",
              input.path(), "give " + a_type(input.type()));
}

}  // namespace detail
}  // namespace sotvsa
