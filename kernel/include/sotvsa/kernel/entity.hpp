// Entity: a named node of the graph that owns signals, parameters and commands.
//
// A concrete entity declares everything in its constructor (configuration may allocate
// and throw) and then only computes (running allocates nothing, throws nothing):
//
//   class Gain : public Entity {
//    public:
//     Gain(Graph& g, std::string name) : Entity(g, std::move(name), "Gain") {
//       add_parameter("k", k_, "gain");
//     }
//    private:
//     double k_ = 1.0;
//     Input<Eigen::VectorXd>& u_ = add_input<Eigen::VectorXd>("u", "input");
//     Output<Eigen::VectorXd>& y_ = add_output<Eigen::VectorXd>("y", "k u",
//         [this](Eigen::VectorXd& y, Tick t) { y = k_ * u_(t); });
//   };
//
// An entity with discrete state (an integrator, a simulator) overrides sample() and
// commit(): after the sinks of tick t are evaluated, the graph calls sample(t) on every
// stateful entity (read inputs at t, compute the next state) and then commit(t) (make it
// current). Its state outputs depend on no input, so feedback loops through them are not
// cycles: this is the explicit unit delay.
#pragma once

#include "sotvsa/kernel/command.hpp"
#include "sotvsa/kernel/error.hpp"
#include "sotvsa/kernel/signal.hpp"

#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <tuple>
#include <optional>
#include <vector>

namespace sotvsa {

class RateGroup;

namespace detail {
// The signal type that carries a member of type M (Entity::add_output_of): a fixed-size
// Eigen vector or matrix as the dynamic one the signals use, anything else as itself.
template <class M>
struct SignalType {
  using type = M;
};
template <class M>
  requires std::is_base_of_v<Eigen::MatrixBase<M>, M>
struct SignalType<M> {
  using type = std::conditional_t<M::ColsAtCompileTime == 1, Eigen::VectorXd, Eigen::MatrixXd>;
};
template <class M>
using SignalTypeOf = typename SignalType<M>::type;
}  // namespace detail

class Entity {
public:
  Entity(Graph& graph, std::string name, std::string class_name, std::string doc = {});
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  virtual ~Entity();

  const std::string& name() const { return name_; }
  const std::string& class_name() const { return class_name_; }
  const std::string& doc() const { return doc_; }
  Graph& graph() const { return *graph_; }
  // The rate group that ticks it (the graph's base group unless assigned).
  RateGroup& group() const { return *group_; }

  // Signals, parameters and commands, in declaration order.
  const std::vector<std::unique_ptr<SignalBase>>& signals() const { return signals_; }
  SignalBase* find_signal(const std::string& name) const;
  SignalBase& signal(const std::string& name) const;  // throws, listing the known names
  const std::vector<Parameter>& parameters() const { return parameters_; }
  const Parameter* find_parameter(const std::string& name) const;
  const std::vector<Command>& commands() const { return commands_; }
  const Command* find_command(const std::string& name) const;

  Value get_parameter(const std::string& name) const;
  void set_parameter(const std::string& name, const Value& value);
  std::optional<Value> call(const std::string& command, const std::vector<Value>& args);

  // Discrete state update, see the header comment. Called only when stateful().
  bool stateful() const { return stateful_; }
  virtual void sample(Tick) {}
  virtual void commit(Tick) {}
  // Called before a run starts (validate wiring, allocate what the run needs).
  virtual void prepare() {}
  // Called when a run ends (flush files, publish what is pending).
  virtual void finish_run() {}
  // Another entity's signal is about to disappear: drop any pointer to it.
  virtual void forget_signal(const SignalBase&) {}

  // Parameter changes bump this; outputs recompute when it moved.
  const std::uint64_t& parameter_serial() const { return param_serial_; }
  // Profiling: exclusive time spent in this entity's signals' computes and in its
  // sample() and commit() calls.
  std::int64_t profile_ns() const { return profile_ns_; }
  std::int64_t profile_computes() const { return profile_computes_; }
  std::int64_t profile_state_calls() const { return profile_state_calls_; }
  void reset_profile() { profile_ns_ = profile_computes_ = profile_state_calls_ = 0; }

protected:
  template <class T, class Fn>
  Output<T>& add_output(std::string name, std::string doc, Fn&& compute) {
    auto s = std::make_unique<Output<T>>(*this, checked_new_name(name), std::move(doc),
                                         std::forward<Fn>(compute));
    auto& ref = *s;
    register_signal(std::move(s));
    return ref;
  }
  template <class T>
  Input<T>& add_input(std::string name, std::string doc) {
    std::string checked = checked_new_name(name);
    // From the graph's block of inputs (two to a cache line, signal.hpp).
    std::unique_ptr<Input<T>> s(new (graph()) Input<T>(*this, std::move(checked), std::move(doc)));
    auto& ref = *s;
    register_signal(std::move(s));
    return ref;
  }

  // A parameter bound to a member. `check` may throw Error to refuse a value;
  // `changed` runs after a successful set (e.g. resize buffers).
  template <class T>
  void add_parameter(std::string name, T& storage, std::string doc,
                     std::type_identity_t<std::function<void(const T&)>> check = {},
                     std::function<void()> changed = {});

  void add_command(std::string name, std::string doc, std::vector<Argument> args, Command::Fn fn);
  // A command whose arguments arrive typed: fn's parameters (double, std::int64_t, bool,
  // Eigen::VectorXd, Eigen::MatrixXd, std::string, by value or const reference) declare
  // the argument types, `args` their names and docs, one per parameter. fn returns void,
  // one of those types, or std::optional<Value>. The kernel checks and converts the
  // arguments (Entity::call) before fn sees them.
  //   add_typed_command("cubic", "...", {{"from", "value at t0"}, {"to", "value at t1"}},
  //                     [this](double from, double to) { ... });
  template <std::size_t N, class Fn>
  void add_typed_command(std::string name, std::string doc, const ArgumentDoc (&args)[N], Fn fn);
  template <class Fn>
  void add_typed_command(std::string name, std::string doc, Fn fn);  // no argument

  // An output of the entity's state (a simulator's q, a delay's y): it reads no input, so
  // feedback through it is no cycle, and it recomputes every tick. Makes the entity
  // stateful (sample/commit are called each tick).
  template <class T, class Fn>
  Output<T>& add_state_output(std::string name, std::string doc, Fn&& compute) {
    set_stateful();
    Output<T>& out = add_output<T>(std::move(name), std::move(doc), std::forward<Fn>(compute));
    out.depends_on({});
    out.set_time_dependent(true);
    return out;
  }

  // A computation several outputs share (a solve, a kinematics pass), run at most once per
  // tick and only when what it reads changed, like a cache entry: `compute(t)` fills the
  // entity's own members; each output that reads them calls the returned signal first,
  // `shared(t)`, which runs it if needed (its value counts the runs, for tests and
  // profiles), or is made by add_output_of. Its dependencies are those of a plain output
  // (every input, unless depends_on() says otherwise).
  template <class Fn>
  Output<std::int64_t>& add_shared_computation(std::string name, std::string doc, Fn compute) {
    return add_output<std::int64_t>(std::move(name), std::move(doc),
                                    [compute = std::move(compute)](std::int64_t& runs, Tick t) mutable {
                                      compute(t);
                                      ++runs;
                                    });
  }

  // An output whose value is a member that a shared computation fills: each compute runs
  // `shared(t)` (if due) and copies `member`, so it reads this tick's result. Its
  // dependencies and time dependence are shared's (declare them on shared, before or after
  // this call). A fixed-size Eigen member (an Eigen::Vector3d) makes a vector or matrix
  // signal.
  //   add_output_of(solve_, "lower", "the lower bounds", lower_);
  // `shared` is usually add_shared_computation's signal, or any output of this entity
  // whose compute fills the member as it computes.
  template <class M>
  Output<detail::SignalTypeOf<M>>& add_output_of(OutputBase& shared, std::string name, std::string doc,
                                                 const M& member) {
    auto s = std::make_unique<Output<detail::SignalTypeOf<M>>>(*this, checked_new_name(name), std::move(doc),
                                                               CopyOf<M>{shared, member});
    auto& ref = *s;
    register_signal(std::move(s));
    return ref;
  }

  // Mark this entity as having discrete state (sample/commit are then called each tick).
  void set_stateful() { stateful_ = true; }
  // Note that the entity's outputs must recompute (internal state changed outside a tick).
  void touch_parameters();

private:
  friend class OutputBase;
  friend class InputBase;
  friend class Graph;
  std::string checked_new_name(const std::string& name) const;
  void register_signal(std::unique_ptr<SignalBase> signal);
  void add_parameter_erased(Parameter parameter);

  Graph* graph_;
  RateGroup* group_ = nullptr;          // set when the graph adopts it
  std::uint64_t* serial_counter_;       // its group's (constants' serials)
  std::string name_, class_name_, doc_;
  std::vector<std::unique_ptr<SignalBase>> signals_;
  std::vector<Parameter> parameters_;
  std::vector<Command> commands_;
  std::uint64_t param_serial_ = 1;
  bool stateful_ = false;
  std::int64_t profile_ns_ = 0, profile_computes_ = 0, profile_state_calls_ = 0;
};

namespace detail {
// The parameter types and result of a lambda or function object (add_typed_command).
template <class F>
struct callable_traits : callable_traits<decltype(&std::remove_cvref_t<F>::operator())> {};
template <class C, class R, class... A>
struct callable_traits<R (C::*)(A...) const> {
  using result = R;
  using args = std::tuple<std::remove_cvref_t<A>...>;
};
template <class C, class R, class... A>
struct callable_traits<R (C::*)(A...)> : callable_traits<R (C::*)(A...) const> {};

// Call fn with the converted arguments unpacked, its result as a command's.
template <class Fn, std::size_t... I>
std::optional<Value> call_typed(Fn& fn, const std::vector<Value>& a, std::index_sequence<I...>) {
  using Args = typename callable_traits<Fn>::args;
  using R = typename callable_traits<Fn>::result;
  if constexpr (std::is_void_v<R>) {
    fn(std::get<std::tuple_element_t<I, Args>>(a[I])...);
    return std::nullopt;
  } else if constexpr (std::is_same_v<std::remove_cvref_t<R>, std::optional<Value>>) {
    return fn(std::get<std::tuple_element_t<I, Args>>(a[I])...);
  } else {
    // Built in place: a Value temporary moved into the optional made GCC 12 warn of a
    // free of a non-heap Eigen object on the path that destroys it (-Wfree-nonheap-object).
    return std::optional<Value>(std::in_place, fn(std::get<std::tuple_element_t<I, Args>>(a[I])...));
  }
}
bool convert_value(const Value& from, ValueType to, Value& out);
[[noreturn]] void throw_parameter_type(const Entity& e, const std::string& name, ValueType expected,
                                       const Value& given);
// A validator refused a value: rethrow its reason with the instance's entity.parameter
// and the refused value (validators are written per class and do not know either).
[[noreturn]] void throw_parameter_refused(const Entity& e, const std::string& name, const Value& given,
                                          const Error& why);
}  // namespace detail

template <class T>
void Entity::add_parameter(std::string name, T& storage, std::string doc,
                           std::type_identity_t<std::function<void(const T&)>> check, std::function<void()> changed) {
  using Stored = std::conditional_t<std::is_same_v<T, int>, std::int64_t, T>;
  static_assert(!std::is_same_v<T, int>, "use std::int64_t for integer parameters");
  Parameter p;
  p.name = name;
  p.type = TypeOf<Stored>::value;
  p.doc = std::move(doc);
  p.get = [&storage] { return Value(storage); };
  p.set = [this, &storage, name, check = std::move(check), changed = std::move(changed)](const Value& v) {
    Value converted;
    if (!detail::convert_value(v, TypeOf<Stored>::value, converted))
      detail::throw_parameter_type(*this, name, TypeOf<Stored>::value, v);
    const auto& typed = std::get<Stored>(converted);
    if (check) {
      try {
        check(typed);
      } catch (const Error& why) {
        detail::throw_parameter_refused(*this, name, converted, why);
      }
    }
    // A `changed` that refuses (e.g. a model that fails to build) leaves the old value.
    Stored old = storage;
    storage = typed;
    if (changed) {
      try {
        changed();
      } catch (...) {
        storage = std::move(old);
        throw;
      }
    }
  };
  add_parameter_erased(std::move(p));
}

template <std::size_t N, class Fn>
void Entity::add_typed_command(std::string name, std::string doc, const ArgumentDoc (&args)[N], Fn fn) {
  using Args = typename detail::callable_traits<Fn>::args;
  static_assert(std::tuple_size_v<Args> == N, "add_typed_command: give one ArgumentDoc per parameter of fn");
  std::vector<Argument> declared;
  declared.reserve(N);
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    (declared.push_back(Argument{args[I].name, TypeOf<std::tuple_element_t<I, Args>>::value, args[I].doc}), ...);
  }(std::make_index_sequence<N>{});
  add_command(std::move(name), std::move(doc), std::move(declared),
              [fn = std::move(fn)](const std::vector<Value>& a) mutable {
                return detail::call_typed(fn, a, std::make_index_sequence<N>{});
              });
}

template <class Fn>
void Entity::add_typed_command(std::string name, std::string doc, Fn fn) {
  static_assert(std::tuple_size_v<typename detail::callable_traits<Fn>::args> == 0,
                "add_typed_command without argument docs: fn takes no argument");
  add_command(std::move(name), std::move(doc), {}, [fn = std::move(fn)](const std::vector<Value>& a) mutable {
    return detail::call_typed(fn, a, std::make_index_sequence<0>{});
  });
}

}  // namespace sotvsa
