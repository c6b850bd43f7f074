#include "sotvsa/kernel/entity.hpp"

#include "sotvsa/kernel/graph.hpp"

#include "named.hpp"

namespace sotvsa {

using detail::find_named;
using detail::list_names;

namespace {
// The names of the entity's lists' items (named.hpp).
const std::string& signal_name(const std::unique_ptr<SignalBase>& s) { return s->name(); }
constexpr auto item_name = [](const auto& item) -> const std::string& { return item.name; };
}  // namespace

Entity::Entity(Graph& graph, std::string name, std::string class_name, std::string doc)
    : graph_(&graph), serial_counter_(graph.serial_counter()), name_(std::move(name)), class_name_(std::move(class_name)), doc_(std::move(doc)) {}

Entity::~Entity() = default;

SignalBase* Entity::find_signal(const std::string& name) const {
  return find_named(signals_, name, signal_name);
}

SignalBase& Entity::signal(const std::string& name) const {
  if (SignalBase* s = find_signal(name)) return *s;
  throw Error(class_name_ + " '" + name_ + "' has no signal '" + name + "'", name_ + "." + name,
              "its signals are: " + list_names(signals_, signal_name));
}

const Parameter* Entity::find_parameter(const std::string& name) const {
  return find_named(parameters_, name, item_name);
}

const Command* Entity::find_command(const std::string& name) const {
  return find_named(commands_, name, item_name);
}

namespace {
const Parameter& existing_parameter(const Entity& e, const std::string& name) {
  if (const Parameter* p = e.find_parameter(name)) return *p;
  throw Error(e.class_name() + " '" + e.name() + "' has no parameter '" + name + "'", e.name(),
              "its parameters are: " + list_names(e.parameters(), item_name));
}
}  // namespace

Value Entity::get_parameter(const std::string& name) const { return existing_parameter(*this, name).get(); }

void Entity::set_parameter(const std::string& name, const Value& value) {
  existing_parameter(*this, name).set(value);
  touch_parameters();
}

void Entity::touch_parameters() {
  ++param_serial_;
  graph_->touch();
}

std::optional<Value> Entity::call(const std::string& command, const std::vector<Value>& args) {
  const Command* c = find_command(command);
  if (!c)
    throw Error(class_name_ + " '" + name_ + "' has no command '" + command + "'", name_,
                "its commands are: " + list_names(commands_, item_name));
  const std::string where = name_ + ":" + c->signature();
  if (args.size() != c->args.size()) {
    // Name the arguments, so the message says what to add or remove, not only a count.
    std::string detail;
    if (args.size() < c->args.size()) {
      detail = ": missing ";
      for (std::size_t i = args.size(); i < c->args.size(); ++i) detail += (i > args.size() ? ", " : "") + c->args[i].name;
    }
    const std::size_t n = c->args.size();
    throw Error(command + " takes " + std::to_string(n) + (n == 1 ? " argument" : " arguments") + ", got " +
                    std::to_string(args.size()) + detail,
                where, "call it as " + c->signature() + "; see help(" + name_ + ")");
  }
  std::vector<Value> converted(args.size());
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (!detail::convert_value(args[i], c->args[i].type, converted[i]))
      throw Error("argument " + std::to_string(i + 1) + " '" + c->args[i].name + "' of " + command + " must be " +
                      a_type(c->args[i].type) + ", got " + a_type(type_of(args[i])),
                  where, c->args[i].doc);
  }
  return c->fn(converted);
}

std::string Entity::checked_new_name(const std::string& name) const {
  if (name.empty()) throw Error("a signal name cannot be empty", name_);
  if (find_signal(name)) throw Error("signal '" + name + "' is declared twice", name_ + "." + name);
  return name;
}

void Entity::register_signal(std::unique_ptr<SignalBase> signal) {
  if (signal->is_input()) {
    auto* in = static_cast<InputBase*>(signal.get());
    for (auto& s : signals_)
      if (!s->is_input()) {
        auto* out = static_cast<OutputBase*>(s.get());
        if (!out->deps_declared_) out->deps_.push_back({.input = in});
      }
  }
  signals_.push_back(std::move(signal));
  if (!signals_.back()->is_input()) static_cast<OutputBase*>(signals_.back().get())->resolve_default_dependencies();
  graph_->touch();
}

void Entity::add_parameter_erased(Parameter parameter) {
  if (find_parameter(parameter.name)) throw Error("parameter '" + parameter.name + "' is declared twice", name_);
  parameters_.push_back(std::move(parameter));
}

void Entity::add_command(std::string name, std::string doc, std::vector<Argument> args, Command::Fn fn) {
  if (find_command(name)) throw Error("command '" + name + "' is declared twice", name_);
  commands_.push_back(Command{std::move(name), std::move(doc), std::move(args), std::move(fn)});
}

std::string Command::signature() const {
  std::string s = name + "(";
  for (std::size_t i = 0; i < args.size(); ++i)
    s += (i ? ", " : "") + args[i].name + ": " + type_name(args[i].type);
  return s + ")";
}

namespace detail {
void throw_parameter_refused(const Entity& e, const std::string& name, const Value& given, const Error& why) {
  const std::string where = e.name() + "." + name;
  throw Error("cannot set " + where + " to " + to_string(given) + ": " + why.what_part(), where,
              why.hint_part().empty() ? "it keeps its value; see help(" + e.name() + ")" : why.hint_part());
}

void throw_parameter_type(const Entity& e, const std::string& name, ValueType expected, const Value& given) {
  throw Error("parameter '" + name + "' of " + e.name() + " is " + a_type(expected) + ", got " +
                  (type_of(given) == ValueType::Int ? "an " : "a ") + describe(type_of(given), shape_of(given)),
              e.name() + "." + name, "give " + a_type(expected));
}
}  // namespace detail

}  // namespace sotvsa
