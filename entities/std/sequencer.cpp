// Sequencer: a scenario's phases (stand, crouch, thrust, flight, landing, ...) as a state
// machine evaluated in the tick, declared once before the run: no Lua runs in the tick.
// A phase has entry actions (set a parameter or an input's constant, plug or unplug an
// input, call a command with fixed arguments or arguments read from signals) and exit
// conditions (a time in the phase; a threshold on an element or the sum of a signal, as a
// level or an edge, after a minimum time), each with the phase it goes to.
//
//   seq = new("Sequencer", "seq")
//   seq:add_phase("flight"); seq:add_phase("landing")
//   seq:set_bool("flight", "sot.r_sole_active", false)     -- a parameter, or an input's constant
//   seq:exit_when("flight", "robot.contacts", -1, ">", 0, 0.05, "")  -- sum > 0, after 0.05 s
//   seq:exit_after("flight", 0.8, "")                       -- or at most 0.8 s ("": the next phase)
//   seq:call("landing", "com_path", "segment")              -- then its arguments, in order:
//   seq:arg_vector({x, y, 0}); seq:arg_fill(2, "robot.com", 2); ...; seq:arg_time(0.6)
// scripts/sequence.lua builds all of it from a table of phases.
//
// Timing, the one rule: the current phase's exit conditions are evaluated in the sample
// phase of tick t on the signals' values at t; the first that holds (in declaration
// order) decides, the values the new phase reads from signals are read then (at t, before
// any state advances), and its entry actions apply in the commit phase of t, so that tick
// t + 1, the new phase's first tick, is the first to see them (arg_time: its time). A phase entered at tick e has lasted
// t - e + 1 ticks after tick t: exit_after(T) makes it last exactly round(T / dt) ticks.
// The first phase is entered before the first run's first tick (arguments read at that
// tick). A phase without exit conditions is final (`done`). At most one transition a tick.
//
// Rate groups: the Sequencer reads (exits, arguments) only signals of its own group. It
// acts on entities of its group at the commit of t, as above; from the base group it may
// also act on a slower group's entities (the whole-body stage's tasks and contacts): those
// actions are posted to that group (Graph::post) and apply at its first tick after t, in
// declaration order, the same tick in every kind of run. Their arguments are read at t
// like the others (arg_time is still the phase's time: a segment starts when the phase
// does, and the group sees it from its next tick on).
//
// Real time: conditions read signals through write_flat into preallocated buffers;
// parameters (bool, number), constants, plugs (Graph::plug_prechecked) and command
// arguments are prepared when declared, so a transition allocates nothing of its own;
// what a target does when set (a vector parameter's copy, a command's own work) is its own.
#include "std_entities.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/error.hpp"
#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/rate_group.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <set>

namespace sotvsa::std_entities {
namespace {

using Eigen::VectorXd;

constexpr double kNotEntered = std::numeric_limits<double>::quiet_NaN();

// A signal read without allocating: its flattened value into a buffer of `count` doubles.
struct Probe {
  SignalBase* signal = nullptr;
  std::string path;
  VectorXd buffer;
  // Reads the first buffer.size() doubles at t; throws if the signal has fewer than `need`.
  const double* read(Tick t, Eigen::Index need, const std::string& who) {
    const Eigen::Index n = signal->write_flat(t, buffer.data(), buffer.size());
    if (n < need || (need == buffer.size() && whole && n != need))
      throw Error(path + " has " + std::to_string(n) + " elements at tick " + std::to_string(t) + " but " + who +
                      " reads " + (whole ? std::to_string(need) : "element " + std::to_string(need - 1)),
                  path, "declare it again with the signal's size");
    return buffer.data();
  }
  bool whole = false;  // the whole value is read (its size must not change)
};

enum class Op { Greater, GreaterEqual, Less, LessEqual, Rises, Falls };

struct Condition {
  bool timed = false;  // exit_after: the time alone
  double seconds = 0.0;  // exit_after's time, or the threshold's minimum time in phase
  Tick ticks = 0;        // the same in ticks (resolved before each run: dt may change)
  Probe probe;
  Eigen::Index element = -1;  // -1: the sum of the elements
  Op op = Op::Greater;
  double threshold = 0.0;
  std::string to;  // target phase ("": the next one)
  int target = -1;
  bool has_previous = false;  // edges: the value at the previous tick of this phase
  double previous = 0.0;
  std::string text;  // for describe() and errors
};

// Where a call's argument comes from, besides its fixed value.
struct ArgumentSource {
  enum class Kind { Time, Whole, Element } kind = Kind::Time;
  std::size_t arg = 0;       // which argument
  Eigen::Index into = -1;    // Element: the element of a vector argument it overwrites (-1: a double argument)
  Eigen::Index element = 0;  // Element: which element of the signal
  double offset = 0.0;       // Time: seconds added to the time of the phase's first tick
  Probe probe;
};

struct Action {
  enum class Kind { Parameter, Constant, Plug, Unplug, Call } kind = Kind::Parameter;
  Entity* entity = nullptr;  // the entity acted on
  RateGroup* route = nullptr;  // a slower group it is posted to (nullptr: applied at once)
  std::string name;          // parameter or command
  Value value;               // Parameter, Constant: the value (converted to the target's type)
  InputBase* input = nullptr;
  OutputBase* source = nullptr;  // Plug
  std::size_t command = 0;       // Call: index in the entity's commands
  std::vector<Value> args;
  std::vector<ArgumentSource> sources;
  std::string text;
};

class Sequencer;

// A phase's actions on one slower group, posted at the phase's entry, applied at that
// group's next tick.
struct PhasePost final : PostedWork {
  Sequencer* owner = nullptr;
  std::size_t phase = 0;
  RateGroup* group = nullptr;
  std::vector<std::size_t> actions;  // indices in the phase's actions, in declaration order
  Tick entry = 0;                    // the phase's first tick (for messages)
  void apply(Tick k) override;
};

struct Phase {
  std::string name;
  std::vector<Action> actions;
  std::vector<Condition> exits;
  std::vector<std::unique_ptr<PhasePost>> posts;  // one per slower group it acts on
};

const char* op_text(Op op) {
  switch (op) {
    case Op::Greater: return ">";
    case Op::GreaterEqual: return ">=";
    case Op::Less: return "<";
    case Op::LessEqual: return "<=";
    case Op::Rises: return "rises above";
    case Op::Falls: return "falls below";
  }
  return "?";
}

// "a double", "an int", "a vector[3]": for messages.
std::string a_described(const Value& v) {
  return (type_of(v) == ValueType::Int ? "an " : "a ") + sotvsa::describe(type_of(v), shape_of(v));
}

std::string number_text(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

class Sequencer final : public Entity {
public:
  Sequencer(Graph& g, std::string name)
      : Entity(g, std::move(name), "Sequencer",
               "phases with entry actions and exit conditions, evaluated in the tick: the exits of the current "
               "phase are tested on the signals at tick t, the next phase's actions apply after tick t (tick t + 1 "
               "sees them); declare before the first run (scripts/sequence.lua)") {
    set_stateful();
    add_parameter("history", history_capacity_, "rows kept by entries() (preallocated)", [](const std::int64_t& n) {
      if (n < 1 || n > 1000000) throw Error("history must be within [1, 1e6]");
    }, [this] { size_history(); });
    declare_commands();
  }

  // The entities its actions act on (parameters, constants, plugs' inputs, commands), in
  // the order first declared: in its rate group or, from the base group, in a slower one
  // (prepare() refuses any other, and signals read of another group).
  std::vector<Entity*> targets() const {
    std::vector<Entity*> out;
    for (const Phase& p : phases_)
      for (const Action& a : p.actions)
        if (a.entity && std::find(out.begin(), out.end(), a.entity) == out.end()) out.push_back(a.entity);
    return out;
  }

  void prepare() override {
    if (!broken_.empty())
      throw Error(name() + ": " + broken_, name(), "delete this Sequencer and declare a new one");
    if (phases_.empty()) return;
    for (std::size_t i = 0; i < phases_.size(); ++i) {
      for (Condition& c : phases_[i].exits) {
        c.target = resolve_target(static_cast<int>(i), c.to, c.text);
        c.ticks = graph().ticks_for(c.seconds);
      }
      for (Action& a : phases_[i].actions) {
        if (a.kind == Action::Kind::Call) check_complete(a);
        if (a.kind == Action::Kind::Plug) check_plug(*a.source, *a.input, "phase '" + phases_[i].name + "'");
      }
    }
    if (pending_args_) check_complete(*pending_args_);
    route_actions();
    if (current_ < 0) {  // the first phase, before the first tick of this run
      const Tick t = graph().now();
      read_arguments(0, t, t);
      enter(0, t);
    }
  }

  void sample(Tick t) override {
    next_ = -1;
    // Not started, or an entity it reads or acts on was deleted during a run (forced):
    // it stops switching (the next run refuses to start, saying why).
    if (current_ < 0 || !broken_.empty()) return;
    Phase& p = phases_[static_cast<std::size_t>(current_)];
    const Tick lasted = t - entered_at_ + 1;
    for (Condition& c : p.exits) {
      if (holds(c, t, lasted) && next_ < 0) next_ = c.target;
    }
    if (next_ >= 0) read_arguments(next_, t, t + 1);
  }

  void commit(Tick t) override {
    if (next_ < 0) return;
    const int next = next_;
    next_ = -1;
    enter(next, t + 1);
  }

  // A phase's actions on a slower group, at that group's tick k (PhasePost::apply).
  void apply_posted(PhasePost& post, Tick k) {
    if (!broken_.empty()) return;  // an entity it acts on was deleted: nothing to apply
    Phase& phase = phases_[post.phase];
    for (std::size_t i : post.actions) {
      Action& a = phase.actions[i];
      try {
        apply(a);
      } catch (const Error& e) {
        throw Error(name() + " entering phase '" + phase.name + "' at tick " + std::to_string(post.entry) + ": " +
                        a.text + " was refused (in rate group '" + post.group->name() + "', its tick " +
                        std::to_string(k) + "): " + e.what_part(),
                    name() + " (phase " + phase.name + ")", e.hint_part().empty() ? "fix the declaration" : e.hint_part());
      }
    }
  }

  void forget_signal(const SignalBase& s) override {
    // An entity it reads or acts on is being deleted: refuse to run rather than dangle.
    const Entity* gone = &s.entity();
    auto drop = [&](Probe& probe) {
      if (probe.signal && (probe.signal == &s || &probe.signal->entity() == gone)) {
        probe.signal = nullptr;
        note_broken("it reads " + probe.path + ", whose entity was deleted");
      }
    };
    for (Phase& p : phases_) {
      for (Condition& c : p.exits) drop(c.probe);
      for (Action& a : p.actions) {
        for (ArgumentSource& src : a.sources) drop(src.probe);
        if (a.entity == gone || a.input == &s || a.source == &s) {
          a.entity = nullptr;
          a.input = nullptr;
          a.source = nullptr;
          a.kind = Action::Kind::Unplug;  // never applied: prepare() refuses to run
          note_broken("phase '" + p.name + "' acts on an entity that was deleted (" + a.text + ")");
        }
      }
    }
  }

private:
  // ---- declaration ------------------------------------------------------------------------

  void declare_commands() {
    using std::string;
    add_typed_command("add_phase", "declare the next phase (the first declared is the first run); name: letters, digits, _",
                      {{"name", "the phase's name"}}, [this](const string& name) { add_phase(name); });
    add_typed_command("set_bool", "on entering `phase`, set a bool parameter or input constant 'entity.name'",
                      {{"phase", "phase name"}, {"target", "entity.parameter or entity.input"}, {"value", "the value"}},
                      [this](const string& phase, const string& target, bool value) { add_set(phase, target, Value(value)); });
    add_typed_command("set_number", "on entering `phase`, set a number parameter or input constant 'entity.name'",
                      {{"phase", "phase name"}, {"target", "entity.parameter or entity.input"}, {"value", "the value"}},
                      [this](const string& phase, const string& target, double value) { add_set(phase, target, Value(value)); });
    add_typed_command("set_vector", "on entering `phase`, set a vector parameter or input constant 'entity.name' (an "
                                    "input's constant is copied without allocating; a vector parameter allocates)",
                      {{"phase", "phase name"}, {"target", "entity.parameter or entity.input"}, {"value", "the value"}},
                      [this](const string& phase, const string& target, const VectorXd& value) {
                        add_set(phase, target, Value(value));
                      });
    add_typed_command("set_from", "on entering `phase`, set a number or vector parameter or input constant 'entity.name' "
                                  "to the value of a signal at the deciding tick (a sample and hold)",
                      {{"phase", "phase name"}, {"target", "entity.parameter or entity.input"},
                       {"signal", "entity.signal (same type and size)"}},
                      [this](const string& phase, const string& target, const string& signal) {
                        add_set_from(phase, target, signal);
                      });
    add_typed_command("plug", "on entering `phase`, plug output `from` into input `to` (checked now and before each run)",
                      {{"phase", "phase name"}, {"from", "entity.output"}, {"to", "entity.input"}},
                      [this](const string& phase, const string& from, const string& to) { add_plug(phase, from, to); });
    add_typed_command("unplug", "on entering `phase`, unplug input `to` (back to its entity's default, if it has one)",
                      {{"phase", "phase name"}, {"to", "entity.input"}},
                      [this](const string& phase, const string& to) { add_unplug(phase, to); });
    add_typed_command("call", "on entering `phase`, call entity:command; give its arguments next, in order (arg_*)",
                      {{"phase", "phase name"}, {"entity", "entity name"}, {"command", "command name"}},
                      [this](const string& phase, const string& entity, const string& command) {
                        add_call(phase, entity, command);
                      });
    add_typed_command("arg_number", "next argument of the last call: a number", {{"value", "the value"}},
                      [this](double value) { add_fixed_arg(Value(value)); });
    add_typed_command("arg_bool", "next argument of the last call: a bool", {{"value", "the value"}},
                      [this](bool value) { add_fixed_arg(Value(value)); });
    add_typed_command("arg_vector", "next argument of the last call: a vector (arg_fill overwrites elements of it)",
                      {{"value", "the value"}}, [this](const VectorXd& value) { add_fixed_arg(Value(value)); });
    add_typed_command("arg_string", "next argument of the last call: a string", {{"value", "the value"}},
                      [this](const string& value) { add_fixed_arg(Value(value)); });
    add_typed_command("arg_time", "next argument of the last call: the time [s] of the phase's first tick plus offset (the "
                                  "signals were read one tick before: -dt for the time they were read at)",
                      {{"offset", "seconds added"}}, [this](double offset) { add_time_arg(offset); });
    add_typed_command("arg_signal", "next argument of the last call: the whole value of a signal (a number or vector) at "
                                    "the tick the arguments are read at",
                      {{"signal", "entity.signal"}}, [this](const string& signal) { add_signal_arg(signal, -1, -1); });
    add_typed_command("arg_element", "next argument of the last call: element `index` (0-based) of a signal, a number",
                      {{"signal", "entity.signal"}, {"index", "0-based element"}},
                      [this](const string& signal, std::int64_t index) { add_signal_arg(signal, index, -1); });
    add_typed_command("arg_fill", "overwrite element `into` of the last call's last (vector) argument with element `index` "
                                  "of a signal, when read",
                      {{"into", "0-based element of the argument"}, {"signal", "entity.signal"},
                       {"index", "0-based element of the signal"}},
                      [this](std::int64_t into, const string& signal, std::int64_t index) {
                        add_signal_arg(signal, index, into);
                      });
    add_typed_command("exit_after", "leave `phase` for `to` (\"\": the next phase) once it has lasted `seconds`",
                      {{"phase", "phase name"}, {"seconds", "time in the phase, >= one tick"},
                       {"to", "target phase (\"\": the next declared)"}},
                      [this](const string& phase, double seconds, const string& to) { add_exit_after(phase, seconds, to); });
    add_typed_command(
        "exit_when",
        "leave `phase` for `to` when element `index` of a signal (-1: the sum of its elements) compares to "
        "`threshold` (op: > >= < <= as a level; 'rises' or 'falls' for a crossing since the previous tick), "
        "once the phase has lasted `min_seconds` (a contact event: the sum of the contact flags > 0)",
        {{"phase", "phase name"}, {"signal", "entity.signal"}, {"index", "0-based element, -1: the sum"},
         {"op", "> >= < <= rises falls"}, {"threshold", "the value compared with"},
         {"min_seconds", "time in the phase before it counts (0: at once)"},
         {"to", "target phase (\"\": the next declared)"}},
        [this](const string& phase, const string& signal, std::int64_t index, const string& op, double threshold,
               double min_seconds, const string& to) {
          add_exit_when(phase, signal, index, op, threshold, min_seconds, to);
        });
    add_typed_command("restart", "enter the first phase again before the next run (the declarations are kept)", [this] {
      current_ = -1;
      next_ = -1;
      entered_.setConstant(kNotEntered);
      history_size_ = 0;
      history_dropped_ = 0;
      touch_parameters();
    });
    add_typed_command("phase_name", "the name of phase `index` (0-based; the output `phase`)", {{"index", "phase"}},
                      [this](std::int64_t i) {
                        if (i < 0 || i >= static_cast<std::int64_t>(phases_.size()))
                          throw Error("no phase " + std::to_string(i), name() + ":phase_name",
                                      "phases are 0 to " + std::to_string(phases_.size()) + " - 1: " + phase_list());
                        return phases_[static_cast<std::size_t>(i)].name;
                      });
    add_typed_command("phases", "the phases' names in order, separated by spaces", [this] { return phase_list(); });
    add_typed_command("current", "the current phase's name (\"\" before the first run)", [this] {
      return current_ < 0 ? string() : phases_[static_cast<std::size_t>(current_)].name;
    });
    add_typed_command("entries", "the phases entered, in order, as rows {phase index, tick} (at most `history` rows)",
                      [this] {
                        Eigen::MatrixXd m(static_cast<Eigen::Index>(history_size_), 2);
                        for (std::size_t i = 0; i < history_size_; ++i) {
                          m(static_cast<Eigen::Index>(i), 0) = history_[i].first;
                          m(static_cast<Eigen::Index>(i), 1) = static_cast<double>(history_[i].second);
                        }
                        return m;
                      });
    add_typed_command("targets", "the entities its actions act on (in its rate group, or from the base group in a slower "
                                 "one: those actions apply at that group's next tick), separated by spaces",
                      [this] {
                        string s;
                        for (const Entity* e : targets()) s += (s.empty() ? "" : " ") + e->name();
                        return s;
                      });
    add_typed_command("describe", "the phases, their entry actions and exits, as text", [this] { return describe(); });
  }

  std::string phase_list() const {
    std::string s;
    for (const Phase& p : phases_) s += (s.empty() ? "" : " ") + p.name;
    return s.empty() ? "(none yet)" : s;
  }

  void check_declaring(const std::string& what) const {
    if (current_ >= 0)
      throw Error("cannot " + what + ": the sequence is running (phase '" + phases_[static_cast<std::size_t>(current_)].name +
                      "' since tick " + std::to_string(entered_at_) + ")",
                  name(), "declare every phase before the first run, or restart() first");
  }

  Phase& phase_named(const std::string& phase, const std::string& where) {
    for (Phase& p : phases_)
      if (p.name == phase) return p;
    throw Error("no phase '" + phase + "'", name() + ":" + where,
                "declare it first with add_phase(\"" + phase + "\"); the phases are: " + phase_list());
  }

  void add_phase(const std::string& phase) {
    check_declaring("add a phase");
    end_call();
    bool ok = !phase.empty() && !std::isdigit(static_cast<unsigned char>(phase[0]));
    for (char c : phase) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_');
    if (!ok)
      throw Error("phase name '" + phase + "' is not letters, digits and _ (not starting with a digit)",
                  name() + ":add_phase", "e.g. \"flight\"");
    for (const Phase& p : phases_)
      if (p.name == phase) throw Error("phase '" + phase + "' is declared twice", name() + ":add_phase", "give each phase its own name");
    phases_.push_back(Phase{phase, {}, {}, {}});
    entered_ = VectorXd::Constant(static_cast<Eigen::Index>(phases_.size()), kNotEntered);
    size_history();
    touch_parameters();
  }

  // "entity.name" -> the entity and the name, with an error that lists what exists.
  std::pair<Entity*, std::string> split_target(const std::string& target, const std::string& where) const {
    const auto dot = target.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == target.size())
      throw Error("'" + target + "' is not entity.name", name() + ":" + where, "e.g. \"sot.r_sole_active\" or \"com.p_ref\"");
    Entity* e = graph().find(target.substr(0, dot));
    if (!e) {
      std::string names;
      for (const Entity* x : graph().entities()) names += (names.empty() ? "" : ", ") + x->name();
      throw Error("no entity named '" + target.substr(0, dot) + "' (in " + target + ")", name() + ":" + where,
                  "the entities are: " + names);
    }
    return {e, target.substr(dot + 1)};
  }

  SignalBase& find_signal(const std::string& path, const std::string& where) const {
    auto [e, sig] = split_target(path, where);
    if (SignalBase* s = e->find_signal(sig)) return *s;
    std::string names;
    for (const auto& s : e->signals()) names += (names.empty() ? "" : ", ") + s->name();
    throw Error(e->class_name() + " '" + e->name() + "' has no signal '" + sig + "'", name() + ":" + where,
                "its signals are: " + names);
  }

  void add_set(const std::string& phase, const std::string& target, const Value& value) {
    check_declaring("add an action");
    end_call();
    Phase& p = phase_named(phase, "set");
    auto [e, key] = split_target(target, "set");
    const std::string where = name() + ":set (phase '" + phase + "', " + target + ")";
    Action a;
    a.entity = e;
    a.name = key;
    a.text = "set " + target + " = " + to_string(value);
    if (const Parameter* param = e->find_parameter(key)) {
      if (param->type != ValueType::Bool && param->type != ValueType::Double && param->type != ValueType::Int &&
          param->type != ValueType::Vector)
        throw Error(target + " is " + a_type(param->type) + " parameter", where, "a Sequencer sets bool, number and vector parameters");
      if (!detail::convert_value(value, param->type, a.value))
        throw Error("parameter " + target + " is " + a_type(param->type) + ", got " + a_described(value),
                    where, "give " + a_type(param->type) + " (set_bool, set_number or set_vector)");
      if (param->type == ValueType::Vector) {
        const Value now = param->get();
        const auto n = std::get<VectorXd>(now).size(), m = std::get<VectorXd>(a.value).size();
        if (n != m)
          throw Error("parameter " + target + " has " + std::to_string(n) + " elements, the value " + std::to_string(m),
                      where, "give a vector of " + std::to_string(n));
      }
      a.kind = Action::Kind::Parameter;
    } else if (SignalBase* s = e->find_signal(key)) {
      if (!s->is_input())
        throw Error(target + " is an output, computed by its entity", where, "set an input or a parameter");
      auto& in = static_cast<InputBase&>(*s);
      if (in.type() != ValueType::Bool && in.type() != ValueType::Double && in.type() != ValueType::Int &&
          in.type() != ValueType::Vector)
        throw Error(target + " is " + a_type(in.type()) + " input", where, "a Sequencer sets bool, number and vector inputs");
      if (!detail::convert_value(value, in.type(), a.value))
        throw Error("input " + target + " (" + in.describe_type() + ") cannot take " + a_described(value),
                    where, "give " + a_type(in.type()) + " (set_bool, set_number or set_vector)");
      detail::check_shape_for_constant(in, shape_of(a.value));
      a.kind = Action::Kind::Constant;
      a.input = &in;
    } else {
      std::string names;
      for (const auto& q : e->parameters()) names += (names.empty() ? "" : ", ") + q.name;
      for (const auto& q : e->signals())
        if (q->is_input()) names += (names.empty() ? "" : ", ") + q->name();
      throw Error(e->class_name() + " '" + e->name() + "' has no parameter or input '" + key + "'", where,
                  "its parameters and inputs are: " + names);
    }
    p.actions.push_back(std::move(a));
  }

  void add_set_from(const std::string& phase, const std::string& target, const std::string& path) {
    SignalBase& s = find_signal(path, "set_from");
    const std::string where = name() + ":set_from (phase '" + phase + "', " + target + ")";
    auto [e, key] = split_target(target, "set_from");
    const Parameter* param = e->find_parameter(key);
    const SignalBase* in = param ? nullptr : e->find_signal(key);
    const ValueType want = param ? param->type : in ? in->type() : ValueType::String;
    if (s.type() == ValueType::String || s.type() == ValueType::Matrix)
      throw Error(path + " is " + a_type(s.type()), where, "set_from copies a number, bool or vector signal");
    const Eigen::Index n = flat_size_of(s, "set_from");
    if (want == ValueType::Double && n != 1)
      throw Error(target + " is a number, " + path + " gives " + s.describe_type(), where,
                  "copy a signal of one element into a number");
    if (want != ValueType::Double && want != ValueType::Vector && (param || in))
      throw Error(target + " is " + a_type(want), where, "set_from sets a number or a vector");
    // Declared as a set of a value of the target's type and the signal's size: the same checks.
    const Value initial = want == ValueType::Double ? Value(0.0) : Value(VectorXd(VectorXd::Zero(n)));
    add_set(phase, target, initial);
    Action& a = phase_named(phase, "set_from").actions.back();
    ArgumentSource src;
    src.kind = ArgumentSource::Kind::Whole;
    src.probe.signal = &s;
    src.probe.path = path;
    src.probe.whole = true;
    src.probe.buffer.setZero(n);
    a.sources.push_back(std::move(src));
    a.text = "set " + target + " = " + path + " (read at the deciding tick)";
  }

  // A plug is refused as Graph::plug refuses it: an input, an output, the types, the
  // sizes where both are known, and a cycle (the path of the output's dependencies).
  void check_plug(OutputBase& from, InputBase& to, const std::string& where) const {
    if (from.type() != to.type())
      throw Error("cannot plug " + from.path() + " (" + from.describe_type() + ") into " + to.path() + " (" +
                      to.describe_type() + "): the types differ",
                  where, "plug an output of the same type");
    if (from.shape().known() && to.shape().known() && !(from.shape() == to.shape()))
      throw Error("cannot plug " + from.path() + " (" + from.describe_type() + ") into " + to.path() + " (" +
                      to.describe_type() + "): the sizes differ",
                  where, "select the right part with a Selection entity, or resize one of them");
    std::set<const OutputBase*> seen;
    std::vector<const OutputBase*> stack{&from};
    while (!stack.empty()) {
      const OutputBase* o = stack.back();
      stack.pop_back();
      if (!seen.insert(o).second) continue;
      for (InputBase* in : o->dependencies()) {
        if (in == &to)
          throw Error("plugging " + from.path() + " into " + to.path() + " would close a cycle (" + from.path() +
                          " depends on " + to.path() + ")",
                      where, "break the loop with a unit delay (UnitDelay, Integrator, a simulator's state)");
        if (in->source()) stack.push_back(in->source());
      }
    }
  }

  void add_plug(const std::string& phase, const std::string& from, const std::string& to) {
    check_declaring("add an action");
    end_call();
    Phase& p = phase_named(phase, "plug");
    SignalBase& f = find_signal(from, "plug");
    SignalBase& t = find_signal(to, "plug");
    const std::string where = name() + ":plug (phase '" + phase + "')";
    if (f.is_input()) throw Error("cannot plug from " + from + ": it is an input", where, "plug(phase, output, input)");
    if (!t.is_input()) throw Error("cannot plug into " + to + ": it is an output", where, "plug(phase, output, input)");
    auto& out = static_cast<OutputBase&>(f);
    auto& in = static_cast<InputBase&>(t);
    if (dynamic_cast<const BoundaryBase*>(&in.entity()))
      throw Error("cannot plug into " + to + ": it is a rate-group boundary (plugging it changes the groups' layout)",
                  where, "plug into the input the boundary feeds, inside one group");
    check_plug(out, in, where);
    Action a;
    a.kind = Action::Kind::Plug;
    a.entity = &in.entity();
    a.source = &out;
    a.input = &in;
    a.text = "plug " + from + " -> " + to;
    p.actions.push_back(std::move(a));
  }

  void add_unplug(const std::string& phase, const std::string& to) {
    check_declaring("add an action");
    end_call();
    Phase& p = phase_named(phase, "unplug");
    SignalBase& t = find_signal(to, "unplug");
    if (!t.is_input())
      throw Error("cannot unplug " + to + ": it is an output", name() + ":unplug (phase '" + phase + "')", "give an input");
    Action a;
    a.kind = Action::Kind::Unplug;
    a.entity = &t.entity();
    a.input = &static_cast<InputBase&>(t);
    a.text = "unplug " + to;
    p.actions.push_back(std::move(a));
  }

  void add_call(const std::string& phase, const std::string& entity, const std::string& command) {
    check_declaring("add an action");
    end_call();
    Phase& p = phase_named(phase, "call");
    Entity* e = graph().find(entity);
    if (!e) throw Error("no entity named '" + entity + "'", name() + ":call (phase '" + phase + "')", "create it first");
    const auto& commands = e->commands();
    auto it = std::find_if(commands.begin(), commands.end(), [&](const Command& c) { return c.name == command; });
    if (it == commands.end()) {
      std::string names;
      for (const auto& c : commands) names += (names.empty() ? "" : ", ") + c.name;
      throw Error(e->class_name() + " '" + entity + "' has no command '" + command + "'",
                  name() + ":call (phase '" + phase + "')", "its commands are: " + (names.empty() ? "(none)" : names));
    }
    Action a;
    a.kind = Action::Kind::Call;
    a.entity = e;
    a.name = command;
    a.command = static_cast<std::size_t>(it - commands.begin());
    a.args.reserve(it->args.size());
    a.text = "call " + entity + ":" + it->signature();
    p.actions.push_back(std::move(a));
    pending_args_ = &p.actions.back();
    if (it->args.empty()) complete_call();
  }

  const Command& command_of(const Action& a) const { return a.entity->commands()[a.command]; }

  // The last call, to which an argument is added: its next argument's declaration.
  const Argument& next_argument(const std::string& what) {
    if (!pending_args_)
      throw Error(what + " without a call to give it to", name() + ":" + what,
                  "declare call(phase, entity, command) first, then its arguments in order");
    const Command& c = command_of(*pending_args_);
    if (pending_args_->args.size() >= c.args.size())
      throw Error(c.name + " takes " + std::to_string(c.args.size()) + " arguments; this would be one more",
                  name() + ":" + what + " (" + pending_args_->text + ")", "call it as " + c.signature());
    return c.args[pending_args_->args.size()];
  }

  std::string argument_where(const std::string& what) const {
    return name() + ":" + what + " (argument " + std::to_string(pending_args_->args.size() + 1) + " of " +
           pending_args_->text + ")";
  }

  void push_argument(Value v) {
    pending_args_->args.push_back(std::move(v));
    if (pending_args_->args.size() == command_of(*pending_args_).args.size()) complete_call();
  }

  void add_fixed_arg(const Value& value) {
    const Argument& arg = next_argument("arg");
    Value converted;
    if (!detail::convert_value(value, arg.type, converted))
      throw Error("argument '" + arg.name + "' must be " + a_type(arg.type) + ", got " + a_type(type_of(value)),
                  argument_where("arg"), arg.doc);
    push_argument(std::move(converted));
  }

  void add_time_arg(double offset) {
    const Argument& arg = next_argument("arg_time");
    if (arg.type != ValueType::Double)
      throw Error("argument '" + arg.name + "' is " + a_type(arg.type) + ", a time is a double", argument_where("arg_time"), arg.doc);
    if (!std::isfinite(offset)) throw Error("the offset must be a finite number of seconds", argument_where("arg_time"));
    ArgumentSource src;
    src.kind = ArgumentSource::Kind::Time;
    src.arg = pending_args_->args.size();
    src.offset = offset;
    pending_args_->sources.push_back(std::move(src));
    push_argument(Value(0.0));
  }

  // Whole signal (element < 0, into < 0), an element as a double argument (into < 0), or an
  // element into element `into` of the last (vector) argument.
  void add_signal_arg(const std::string& path, std::int64_t element, std::int64_t into) {
    const std::string what = into >= 0 ? "arg_fill" : element >= 0 ? "arg_element" : "arg_signal";
    if (!pending_args_ && into >= 0)
      throw Error("arg_fill without a call", name() + ":arg_fill", "declare call(...) and its vector argument first");
    SignalBase& s = find_signal(path, what);
    ArgumentSource src;
    src.probe.signal = &s;
    src.probe.path = path;
    if (into >= 0) {
      // the previous argument of the pending call (not yet complete), or of the call just completed
      Action* call = pending_args_ ? pending_args_ : last_call_;
      if (!call || call->args.empty() || type_of(call->args.back()) != ValueType::Vector)
        throw Error("arg_fill needs a vector argument before it", name() + ":arg_fill", "give arg_vector(...) first");
      const auto n = std::get<VectorXd>(call->args.back()).size();
      if (into >= n)
        throw Error("element " + std::to_string(into) + " is past the vector argument's " + std::to_string(n) + " elements",
                    name() + ":arg_fill", "elements are 0-based");
      if (element < 0) throw Error("the signal's element must be >= 0 (0-based)", name() + ":arg_fill");
      src.kind = ArgumentSource::Kind::Element;
      src.arg = call->args.size() - 1;
      src.into = into;
      src.element = element;
      src.probe.buffer.setZero(element + 1);
      call->sources.push_back(std::move(src));
      return;
    }
    const Argument& arg = next_argument(what);
    if (element >= 0) {
      if (arg.type != ValueType::Double)
        throw Error("argument '" + arg.name + "' is " + a_type(arg.type) + ", an element is a double", argument_where(what), arg.doc);
      src.kind = ArgumentSource::Kind::Element;
      src.element = element;
      src.probe.buffer.setZero(element + 1);
      src.arg = pending_args_->args.size();
      pending_args_->sources.push_back(std::move(src));
      push_argument(Value(0.0));
      return;
    }
    const Eigen::Index n = flat_size_of(s, what);
    src.kind = ArgumentSource::Kind::Whole;
    src.probe.whole = true;
    src.probe.buffer.setZero(n);
    src.arg = pending_args_->args.size();
    Value initial;
    if (arg.type == ValueType::Double && n == 1 && s.type() != ValueType::Vector && s.type() != ValueType::Matrix)
      initial = Value(0.0);
    else if (arg.type == ValueType::Vector && s.type() == ValueType::Vector)
      initial = Value(VectorXd(VectorXd::Zero(n)));
    else
      throw Error("argument '" + arg.name + "' is " + a_type(arg.type) + ", " + path + " gives " + s.describe_type(),
                  argument_where(what), "give a signal of that type, or its elements (arg_element, arg_fill)");
    pending_args_->sources.push_back(std::move(src));
    push_argument(std::move(initial));
  }

  // A signal's number of doubles: its declared shape, else its value now (configuration
  // time, the value may be computed).
  Eigen::Index flat_size_of(SignalBase& s, const std::string& what) const {
    const Shape shape = s.shape();
    if (shape.known()) return shape.rows * (shape.cols < 0 ? 1 : shape.cols);
    try {
      return flat_size(s.value_at(graph().now()));
    } catch (const Error& e) {
      throw Error("the size of " + s.path() + " is not known yet (" + e.what_part() + ")", name() + ":" + what,
                  "wire it first, or read single elements (arg_element, arg_fill, an exit on one element)");
    }
  }

  // A declaration other than an argument ends the argument list of the last call.
  void end_call() {
    pending_args_ = nullptr;
    last_call_ = nullptr;
  }
  // The pending call has all its arguments (arg_fill may still fill its last one).
  void complete_call() {
    last_call_ = pending_args_;
    pending_args_ = nullptr;
  }

  void check_complete(const Action& a) const {
    const Command& c = command_of(a);
    if (a.args.size() != c.args.size()) {
      std::string missing;
      for (std::size_t i = a.args.size(); i < c.args.size(); ++i) missing += (missing.empty() ? "" : ", ") + c.args[i].name;
      throw Error(a.text + " has " + std::to_string(a.args.size()) + " of its " + std::to_string(c.args.size()) +
                      " arguments: missing " + missing,
                  name(), "give them with arg_number, arg_vector, arg_signal, ... after call()");
    }
  }

  Condition& new_exit(const std::string& phase, const std::string& to, const std::string& what) {
    check_declaring("add an exit");
    end_call();
    Phase& p = phase_named(phase, what);
    p.exits.emplace_back();
    p.exits.back().to = to;
    return p.exits.back();
  }

  void add_exit_after(const std::string& phase, double seconds, const std::string& to) {
    if (!(seconds > 0 && std::isfinite(seconds)))
      throw Error("seconds must be finite and > 0, got " + number_text(seconds), name() + ":exit_after (phase '" + phase + "')",
                  "a phase lasts at least one tick");
    phase_named(phase, "exit_after");
    Condition& c = new_exit(phase, to, "exit_after");
    c.timed = true;
    c.seconds = seconds;
    c.text = "after " + number_text(seconds) + " s";
  }

  void add_exit_when(const std::string& phase, const std::string& path, std::int64_t index, const std::string& op,
                     double threshold, double min_seconds, const std::string& to) {
    const std::string where = name() + ":exit_when (phase '" + phase + "')";
    phase_named(phase, "exit_when");
    SignalBase& s = find_signal(path, "exit_when");
    Op o;
    if (op == ">") o = Op::Greater;
    else if (op == ">=") o = Op::GreaterEqual;
    else if (op == "<") o = Op::Less;
    else if (op == "<=") o = Op::LessEqual;
    else if (op == "rises") o = Op::Rises;
    else if (op == "falls") o = Op::Falls;
    else throw Error("unknown comparison '" + op + "'", where, "give one of > >= < <= rises falls");
    if (!std::isfinite(threshold)) throw Error("the threshold must be a finite number", where);
    if (!(min_seconds >= 0 && std::isfinite(min_seconds))) throw Error("min_seconds must be finite and >= 0", where);
    if (index < -1) throw Error("index must be a 0-based element or -1 (the sum)", where);
    if (s.type() == ValueType::String) throw Error(path + " is a string", where, "compare a number, bool or vector signal");
    const Eigen::Index n = index >= 0 ? index + 1 : flat_size_of(s, "exit_when");
    if (s.shape().known() && index >= 0 && index >= flat_size_of(s, "exit_when"))
      throw Error(path + " (" + s.describe_type() + ") has no element " + std::to_string(index), where, "elements are 0-based");
    Condition& c = new_exit(phase, to, "exit_when");
    c.probe.signal = &s;
    c.probe.path = path;
    c.probe.whole = index < 0;
    c.probe.buffer.setZero(n);
    c.element = index;
    c.op = o;
    c.threshold = threshold;
    c.seconds = min_seconds;
    c.text = (index < 0 ? "sum of " + path : path + "[" + std::to_string(index) + "]") + " " + op_text(o) + " " +
             number_text(threshold) + (min_seconds > 0 ? " after " + number_text(min_seconds) + " s" : "");
  }

  int resolve_target(int from, const std::string& to, const std::string& text) const {
    if (to.empty()) {
      if (from + 1 < static_cast<int>(phases_.size())) return from + 1;
      throw Error("the exit '" + text + "' of the last phase '" + phases_[static_cast<std::size_t>(from)].name +
                      "' goes to the next phase, and there is none",
                  name(), "name its target phase, or leave the last phase without exits (final)");
    }
    for (std::size_t i = 0; i < phases_.size(); ++i)
      if (phases_[i].name == to) return static_cast<int>(i);
    throw Error("the exit '" + text + "' of phase '" + phases_[static_cast<std::size_t>(from)].name +
                    "' goes to phase '" + to + "', which is not declared",
                name(), "the phases are: " + phase_list());
  }

  std::string describe() const {
    std::string s;
    for (std::size_t i = 0; i < phases_.size(); ++i) {
      const Phase& p = phases_[i];
      s += std::to_string(i) + " " + p.name + (p.exits.empty() ? " (final)" : "") + "\n";
      for (const Action& a : p.actions) s += "    on entry: " + a.text + "\n";
      for (const Condition& c : p.exits) {
        std::string to = c.to;
        if (to.empty()) to = i + 1 < phases_.size() ? phases_[i + 1].name : "(none)";
        s += "    exit: " + c.text + " -> " + to + "\n";
      }
    }
    if (posts_merged_ > 0)
      s += "posted actions merged (a phase entered again before its group's next tick): " +
           std::to_string(posts_merged_) + "\n";
    return s.empty() ? "(no phases)\n" : s;
  }

  // Its exits and arguments are read on the thread that ticks its rate group: they must
  // be of that group. Its actions apply at once on entities of that group; from the base
  // group, actions on a slower group's entity are posted to it (PhasePost). Each action's
  // route is settled before a run; the posts are rebuilt only when a route changed (work
  // pending across runs is kept; assign() applies pending work before it moves anything).
  void route_actions() {
    const RateGroup& mine = group();
    auto refuse = [&](const std::string& what, const RateGroup& theirs, const std::string& text, const std::string& hint) {
      throw Error(name() + " (rate group '" + mine.name() + "') " + what + " (rate group '" + theirs.name() + "'): " + text,
                  name(), hint);
    };
    const std::string read_hint = "read it through a boundary into '" + mine.name() + "' (boundary(signal, group))";
    bool changed = false;
    for (Phase& p : phases_) {
      for (Action& a : p.actions) {
        RateGroup* route = nullptr;
        if (a.entity && &a.entity->group() != &mine) {
          RateGroup& theirs = a.entity->group();
          if (!mine.is_base() || theirs.is_base())
            refuse("acts on " + a.entity->name(), theirs, a.text,
                   "assign " + name() + " to '" + theirs.name() + "', or to the base group (from which it may act on "
                   "slower groups)");
          route = &theirs;
        }
        if (a.source && &graph().group_of(*a.source) != &a.entity->group())
          refuse("plugs " + a.source->path(), graph().group_of(*a.source), a.text,
                 "plug a boundary's output in '" + a.entity->group().name() + "' (boundary(source, group))");
        for (const ArgumentSource& src : a.sources)
          if (src.probe.signal && &graph().group_of(*src.probe.signal) != &mine)
            refuse("reads " + src.probe.path, graph().group_of(*src.probe.signal), a.text, read_hint);
        changed = changed || route != a.route;
        a.route = route;
      }
      for (const Condition& c : p.exits)
        if (c.probe.signal && &graph().group_of(*c.probe.signal) != &mine)
          refuse("reads " + c.probe.path, graph().group_of(*c.probe.signal), "exit " + c.text, read_hint);
    }
    if (!changed && posts_built_) return;
    for (std::size_t i = 0; i < phases_.size(); ++i) {
      Phase& p = phases_[i];
      p.posts.clear();
      for (std::size_t j = 0; j < p.actions.size(); ++j) {
        RateGroup* g = p.actions[j].route;
        if (!g) continue;
        auto it = std::find_if(p.posts.begin(), p.posts.end(), [g](const auto& post) { return post->group == g; });
        if (it == p.posts.end()) {
          auto post = std::make_unique<PhasePost>();
          post->owner = this;
          post->phase = i;
          post->group = g;
          p.posts.push_back(std::move(post));
          it = p.posts.end() - 1;
        }
        (*it)->actions.push_back(j);
      }
    }
    posts_built_ = true;
  }

  void note_broken(const std::string& why) {
    if (broken_.empty()) broken_ = why;
  }

  // ---- in the tick ------------------------------------------------------------------------

  double value_of(Condition& c, Tick t) {
    const double* x = c.probe.read(t, c.element < 0 ? c.probe.buffer.size() : c.element + 1, name() + "'s exit");
    if (c.element >= 0) return x[c.element];
    double sum = 0.0;
    for (Eigen::Index i = 0; i < c.probe.buffer.size(); ++i) sum += x[i];
    return sum;
  }

  bool holds(Condition& c, Tick t, Tick lasted) {
    if (c.timed) return lasted >= c.ticks;
    const double v = value_of(c, t);
    const bool had = c.has_previous;
    const double before = c.previous;
    c.previous = v;
    c.has_previous = true;
    if (lasted < c.ticks) return false;
    switch (c.op) {
      case Op::Greater: return v > c.threshold;
      case Op::GreaterEqual: return v >= c.threshold;
      case Op::Less: return v < c.threshold;
      case Op::LessEqual: return v <= c.threshold;
      case Op::Rises: return had && before <= c.threshold && v > c.threshold;
      case Op::Falls: return had && before >= c.threshold && v < c.threshold;
    }
    return false;
  }

  // The arguments phase `p` reads from signals, at tick t (before any commit of t), for
  // its entry at tick `entry`.
  void read_arguments(int p, Tick t, Tick entry) {
    for (Action& a : phases_[static_cast<std::size_t>(p)].actions) {
      for (ArgumentSource& src : a.sources) {
        Value& arg = a.kind == Action::Kind::Call ? a.args[src.arg] : a.value;
        switch (src.kind) {
          case ArgumentSource::Kind::Time:
            std::get<double>(arg) = static_cast<double>(entry) * graph().dt() + src.offset;
            break;
          case ArgumentSource::Kind::Element: {
            const double x = src.probe.read(t, src.element + 1, a.text)[src.element];
            if (src.into >= 0) std::get<VectorXd>(arg)[src.into] = x;
            else std::get<double>(arg) = x;
            break;
          }
          case ArgumentSource::Kind::Whole: {
            const double* x = src.probe.read(t, src.probe.buffer.size(), a.text);
            if (auto* v = std::get_if<VectorXd>(&arg)) {
              for (Eigen::Index i = 0; i < v->size(); ++i) (*v)[i] = x[i];
            } else {
              std::get<double>(arg) = x[0];
            }
            break;
          }
        }
      }
    }
  }

  void apply(Action& a) {
    switch (a.kind) {
      case Action::Kind::Parameter: a.entity->set_parameter(a.name, a.value); break;
      case Action::Kind::Constant:
        switch (a.input->type()) {
          case ValueType::Double: static_cast<Input<double>*>(a.input)->set_constant(std::get<double>(a.value)); break;
          case ValueType::Int: static_cast<Input<std::int64_t>*>(a.input)->set_constant(std::get<std::int64_t>(a.value)); break;
          case ValueType::Bool: static_cast<Input<bool>*>(a.input)->set_constant(std::get<bool>(a.value)); break;
          case ValueType::Vector: static_cast<Input<VectorXd>*>(a.input)->set_constant(std::get<VectorXd>(a.value)); break;
          default: break;  // refused when declared
        }
        break;
      case Action::Kind::Plug: graph().plug_prechecked(*a.source, *a.input); break;
      case Action::Kind::Unplug: graph().unplug(*a.input); break;
      case Action::Kind::Call: command_of(a).fn(a.args); break;
    }
  }

  void enter(int p, Tick t) {
    Phase& phase = phases_[static_cast<std::size_t>(p)];
    for (Action& a : phase.actions) {
      if (a.route) continue;  // posted below
      try {
        apply(a);
      } catch (const Error& e) {
        throw Error(name() + " entering phase '" + phase.name + "' at tick " + std::to_string(t) + ": " + a.text +
                        " was refused: " + e.what_part(),
                    name() + " (phase " + phase.name + ")", e.hint_part().empty() ? "fix the declaration" : e.hint_part());
      }
    }
    for (auto& post : phase.posts) {
      post->entry = t;
      // Still pending (the phase entered again before the group's next tick): it applies
      // once, with the arguments read last.
      if (!graph().post(*post->group, *post)) ++posts_merged_;
    }
    for (Condition& c : phase.exits) c.has_previous = false;
    current_ = p;
    entered_at_ = t;
    entered_[p] = static_cast<double>(t);
    if (history_size_ < history_.size()) history_[history_size_++] = {p, t};
    else ++history_dropped_;
    touch_parameters();
  }

  bool posts_built_ = false;
  std::int64_t posts_merged_ = 0;
  std::int64_t history_capacity_ = 64;
  std::vector<Phase> phases_;
  Action* pending_args_ = nullptr;  // the call whose arguments are being given
  Action* last_call_ = nullptr;     // the last call declared (arg_fill after its last argument)
  std::string broken_;
  int current_ = -1, next_ = -1;
  Tick entered_at_ = 0;
  VectorXd entered_;
  // Rows written through when sized (not only reserved): a transition in the tick writes a
  // page already touched, so it takes no page fault.
  std::vector<std::pair<int, Tick>> history_;
  std::size_t history_size_ = 0;
  std::int64_t history_dropped_ = 0;
  void size_history() {
    history_.resize(static_cast<std::size_t>(history_capacity_), {-1, kNever});
    history_size_ = std::min(history_size_, history_.size());
  }

  Output<std::int64_t>& phase_out_ = add_state_output<std::int64_t>(
      "phase", "index of the current phase (0-based; -1 before the first run; phase_name(i) names it)",
      [this](std::int64_t& out, Tick) { out = current_; });
  Output<double>& time_out_ = add_state_output<double>(
      "time", "time in the current phase at tick t [s] (0 at its first tick)",
      [this](double& out, Tick t) { out = current_ < 0 ? 0.0 : static_cast<double>(t - entered_at_) * graph().dt(); });
  Output<bool>& done_out_ = add_state_output<bool>(
      "done", "the current phase is final (it has no exit)",
      [this](bool& out, Tick) { out = current_ >= 0 && phases_[static_cast<std::size_t>(current_)].exits.empty(); });
  Output<VectorXd>& entered_out_ = add_state_output<VectorXd>(
      "entered", "the tick each phase was last entered at (NaN: not yet), in declaration order",
      [this](VectorXd& out, Tick) { out = entered_; });
};

void PhasePost::apply(Tick k) { owner->apply_posted(*this, k); }

}  // namespace

void register_sequencer(EntityFactory& factory) {
  factory.add<Sequencer>("Sequencer", "phases with entry actions and exit conditions, evaluated in the tick");
}

}  // namespace sotvsa::std_entities
