#include "lua_help.hpp"

#include "sotvsa/kernel/factory.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <map>

namespace sotvsa::lua {

namespace {
const std::map<std::string, std::string>& function_docs() {
  static const std::map<std::string, std::string> docs = {
      {"load_plugin", "load_plugin(name or path)  load a plugin (e.g. \"std\") from SOTVSA_PLUGIN_PATH and the "
                      "install folders; its classes become available to new()"},
      {"plugins", "plugins()  names of the loaded plugins"},
      {"classes", "classes()  names of the entity classes that new() can make"},
      {"new", "new(class, name [, {param = value, input = value}])  create an entity; returns it"},
      {"get", "get(name)  the entity called name (also E.name)"},
      {"delete", "delete(entity or name [, force])  remove an entity; what it fed becomes unplugged (back to its "
                 "default); refused during a background run while others read it, unless forced"},
      {"entities", "entities()  names of all entities"},
      {"plug", "plug(output, input)  connect; types, sizes and cycles are checked (also input_entity.in = out)"},
      {"unplug", "unplug(input)  disconnect an input: it returns to its entity's default, if it has one"},
      {"set", "set(input, value)  make an input a constant (also entity.input = value)"},
      {"sink", "sink(signal, ...)  evaluate these signals at every tick, in this order"},
      {"unsink", "unsink(signal)  stop evaluating a sink"},
      {"sinks", "sinks()  the signals evaluated every tick, in order"},
      {"records", "records(tracer)  the signals a tracer records, in column order"},
      {"save", "save(\"graph.lua\")  write a script that rebuilds the graph: plugins, entities with their "
               "parameters and constants, tracers, periods, plugs, sinks (dofile it in a fresh shell)"},
      {"period", "period(entity or output, n)  update every n base ticks and hold in between (zero-order hold)"},
      {"group", "group(name, {period = 10, latency = 10, cpu = 1, priority = 80, max_overruns = 0})  a rate group: "
                "its entities tick every `period` ticks (on their own thread when paced); a result is seen "
                "`latency` ticks later"},
      {"groups", "groups()  the rate groups, base first"},
      {"assign", "assign(entity or {entities}, group)  tick it in that rate group"},
      {"boundary", "boundary(from, to [, name])  carry an output into an input of another rate group (held, "
                   "with the writer group's latency), or into a group: boundary(from, \"base\") (plug its out later); "
                   "returns the Boundary entity (b:set_safe(v), b:set_initial(v))"},
      {"run", "run{seconds = s | ticks = n [, realtime = true] [, threads = true] [, cpu = 0, priority = 90, "
              "lock_memory = true] [, helpers = 1, helper_cpu = 1]}  run here and return statistics (threads: the rate "
              "groups on their own threads, the values are the same; cpu, priority (SCHED_FIFO), lock_memory: a paced "
              "run's thread and memory; helpers: threads that share the MPC bank's solve inside a tick, same values)"},
      {"start", "start{seconds = s | ticks = n [, realtime = false]}  run in the background (real time by "
                "default); the shell stays usable and its changes apply between ticks"},
      {"stop", "stop()  stop a background run; returns its statistics"},
      {"wait", "wait()  wait for a background run to end; returns its statistics"},
      {"running", "running()  true while a background run goes on"},
      {"now", "now()  the current tick"},
      {"time", "time()  the current time in seconds (now() * dt())"},
      {"dt", "dt([seconds])  the base period; set it before running"},
      {"trace", "trace{sig, \"e.sig\", ..., file = \"out.csv\" [, name = \"tracer\", decimation = 1, replace = "
                "false]}  record signals at each tick into a CSV file; a tracer of that name is replaced only if "
                "replace = true"},
      {"dot", "dot([path])  the graph in Graphviz: dot() returns the text; dot(\"g.png\") (.svg .pdf .jpg .gif .ps) "
              "renders it, dot(\"g.dot\") (.gv) writes the text"},
      {"profile", "profile(true|false) turns per-entity timing on/off; profile() returns the report"},
      {"help", "help([entity | signal | \"name\"])  this help, or help about one thing"},
      {"quit", "quit()  leave the shell (also Ctrl-D)"},
  };
  return docs;
}
}  // namespace

std::string general_help() {
  std::string s =
      "sotvsa shell: Lua 5.4 with a signal graph. Entities have signals (e.sig), parameters (e.p = v) and\n"
      "commands (e:cmd(args)); a signal read s(t) gives its value at tick t. e.signals is a table of its\n"
      "signals; s.tick is the tick s was last computed at (nil: never).\n\n";
  for (const auto& [name, doc] : function_docs()) s += "  " + doc + "\n";
  s += "\nTab completes variables and functions, an entity's members (e. e: E.name.), entity names after E.,\n"
       "plugins inside load_plugin(\" and classes inside new(\". Ctrl-C clears the line or stops a run.\n";
  return s;
}

std::string entity_help(const Entity& e) {
  std::string s = e.class_name() + " '" + e.name() + "'";
  if (!e.doc().empty()) s += ": " + e.doc();
  s += "\n";
  s += "  signals:\n";
  for (const auto& sig : e.signals()) {
    s += std::string("    ") + (sig->is_input() ? "in  " : "out ") + sig->name() + " (" + sig->describe_type() + ")";
    if (!sig->doc().empty()) s += "  " + sig->doc();
    if (sig->is_input()) {
      const auto& in = static_cast<const InputBase&>(*sig);
      if (in.source()) s += "  <- " + in.source()->path();
      else if (in.has_constant()) s += "  = constant";
      else s += "  (unplugged)";
      if (!in.source() && in.has_default()) s += " (has a default, restored on unplug)";
    }
    s += "\n";
  }
  if (!e.parameters().empty()) {
    s += "  parameters:\n";
    for (const auto& p : e.parameters())
      s += "    " + p.name + " (" + type_name(p.type) + ") = " + to_string(p.get()) + "  " + p.doc + "\n";
  }
  if (!e.commands().empty()) {
    s += "  commands:\n";
    for (const auto& c : e.commands()) s += "    " + e.name() + ":" + c.signature() + "  " + c.doc + "\n";
  }
  return s;
}

std::string signal_help(const SignalBase& sig) {
  std::string s = std::string(sig.is_input() ? "input " : "output ") + sig.path() + " (" + sig.describe_type() + ")";
  if (!sig.doc().empty()) s += ": " + sig.doc();
  s += "\n";
  if (sig.is_input()) {
    const auto& in = static_cast<const InputBase&>(sig);
    s += in.source() ? "  plugged to " + in.source()->path() + "\n"
                     : (in.has_constant() ? "  a constant\n" : "  unplugged: plug it or set a constant\n");
    if (in.has_default()) s += "  has a default, which unplugging restores\n";
  } else {
    const auto& out = static_cast<const OutputBase&>(sig);
    s += "  depends on:";
    const auto deps = out.dependencies();
    if (deps.empty()) s += " nothing (a source or a state)";
    for (const InputBase* d : deps) s += " " + d->name();
    s += "\n";
    if (out.time_dependent()) s += "  time-dependent: recomputed at every tick\n";
    if (out.period() > 1) s += "  period: " + std::to_string(out.period()) + " ticks (held in between)\n";
  }
  return s;
}

std::string name_help(const Graph& graph, const std::string& name) {
  if (const Entity* e = graph.find(name)) return entity_help(*e);
  if (const EntityClass* c = EntityFactory::instance().find(name))
    return "class " + c->name + " (plugin " + c->plugin + "): " + c->doc + "\n  new(\"" + c->name +
           "\", \"name\") makes one; help(it) lists its signals, parameters and commands\n";
  const auto& docs = function_docs();
  if (auto it = docs.find(name); it != docs.end()) return it->second + "\n";
  return "nothing called '" + name + "': not an entity, a class or a function (see help())\n";
}

}  // namespace sotvsa::lua
