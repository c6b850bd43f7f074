#include "sotvsa/kernel/signal.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/error.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <chrono>

namespace sotvsa {

SignalBase::SignalBase(Entity& owner, std::string name, ValueType type, std::string doc)
    : owner_(&owner), name_(std::move(name)), type_(type), doc_(std::move(doc)) {
  if (type_ == ValueType::Double || type_ == ValueType::Int || type_ == ValueType::Bool) shape_ = {1, 1};
}

std::string SignalBase::path() const { return owner_->name() + "." + name_; }

// ---- outputs ----------------------------------------------------------------------------

OutputBase::OutputBase(Entity& owner, std::string name, ValueType type, std::string doc)
    : SignalBase(owner, std::move(name), type, std::move(doc)),
      epoch_(&owner.graph().epoch()),
      serial_counter_(owner.graph().serial_counter()),
      param_serial_(&owner.parameter_serial()) {}

void OutputBase::set_period(Tick period) {
  if (period < 1)
    throw Error("period must be at least 1 tick, got " + std::to_string(period), path(),
                "a period is the number of base ticks between two updates");
  period_ = period;
  invalidate();
}

void OutputBase::depends_on(std::vector<InputBase*> inputs) {
  deps_.clear();
  for (InputBase* in : inputs) {
    if (&in->entity() != owner_)
      throw Error("an output can depend only on inputs of its own entity, not on " + in->path(), path());
    deps_.push_back({in, 0});
  }
  deps_declared_ = true;
  invalidate();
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
  for (const auto& s : owner_->signals())
    if (s->is_input()) deps_.push_back({static_cast<InputBase*>(s.get()), 0});
}

void OutputBase::refresh_slow(Tick t) {
  if (evaluating_)
    throw Error("evaluation loop: " + path() + " was read again while it was being computed", path(),
                "a compute function must not read its own entity's outputs through the graph; "
                "break feedback with a unit delay (a stateful entity)");
  const Tick te = period_ > 1 ? t - ((t % period_) + period_) % period_ : t;
  const bool params_moved = seen_param_serial_ != *param_serial_;

  // Zero-order hold: inside a period that was already computed, keep the value.
  if (period_ > 1 && serial_valid_ && computed_tick_ == te && !params_moved) {
    checked_tick_ = t;
    checked_epoch_ = *epoch_;
    return;
  }

  struct Guard {
    bool& flag;
    ~Guard() { flag = false; }
  } guard{evaluating_};
  evaluating_ = true;

  bool need = !serial_valid_ || params_moved || (time_dependent_ && computed_tick_ != te);
  for (auto& d : deps_) {
    d.input->refresh(te);
    if (d.input->serial() != d.seen_serial) need = true;
  }
  if (need) {
    Graph& g = owner_->graph();
    if (g.profiling_) {
      using Clock = std::chrono::steady_clock;
      const auto start = Clock::now();
      const std::int64_t saved_child = g.profile_child_ns_;
      g.profile_child_ns_ = 0;
      compute(te);
      const std::int64_t elapsed =
          std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count();
      owner_->profile_ns_ += elapsed - g.profile_child_ns_;
      owner_->profile_computes_ += 1;
      g.profile_child_ns_ = saved_child + elapsed;
    } else {
      compute(te);
    }
    for (auto& d : deps_) d.seen_serial = d.input->serial();
    seen_param_serial_ = *param_serial_;
    computed_tick_ = te;
    serial_ = ++*serial_counter_;
    serial_valid_ = true;
  }
  checked_tick_ = t;
  checked_epoch_ = *epoch_;
}

// ---- inputs -----------------------------------------------------------------------------

InputBase::InputBase(Entity& owner, std::string name, ValueType type, std::string doc)
    : SignalBase(owner, std::move(name), type, std::move(doc)) {}

void InputBase::throw_unplugged() const {
  throw Error("input " + path() + " (" + describe_type() + ") is neither plugged nor set to a constant", path(),
              "plug an output into it, e.g. plug(other.out, " + path() + "), or set a constant, e.g. " + path() +
                  " = value");
}

void InputBase::bump_constant() {
  source_ = nullptr;
  has_constant_ = true;
  constant_serial_ = ++*owner_->graph().serial_counter();
  owner_->graph().touch();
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
  throw Error("cannot set " + input.path() + " (" + input.describe_type() + ") to a " +
                  describe(type_of(value), shape_of(value)) + " value",
              input.path(), std::string("give a ") + type_name(input.type()));
}

}  // namespace detail
}  // namespace sotvsa
