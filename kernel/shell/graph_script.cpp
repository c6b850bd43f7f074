#include "graph_script.hpp"

#include "lua_values.hpp"

#include "sotvsa/kernel/factory.hpp"
#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"
#include "sotvsa/kernel/tracer.hpp"

#include <set>

namespace sotvsa::lua {

namespace {

std::string quoted(const std::string& s) { return lua_literal(Value(s)); }

// The fields of new()'s table for `e`: its parameters and input constants that differ
// from those of `fresh`, a new entity of its class that receives the same parameters.
std::string differing_fields(Entity& e, Entity& fresh) {
  std::string fields;
  auto add = [&](const std::string& name, const Value& v) {
    fields += (fields.empty() ? "" : ", ") + name + " = " + lua_literal(v);
  };
  for (const Parameter& p : e.parameters()) {
    const Value v = e.get_parameter(p.name);
    if (fresh.find_parameter(p.name) && lua_literal(fresh.get_parameter(p.name)) == lua_literal(v)) continue;
    add(p.name, v);
    try {
      fresh.set_parameter(p.name, v);  // later defaults follow it (sizes, per-joint signals)
    } catch (const std::exception&) {
      // the script will meet the same refusal when it runs: nothing better to compare with
    }
  }
  for (const auto& s : e.signals()) {
    if (!s->is_input()) continue;
    auto& in = static_cast<InputBase&>(*s);
    if (in.source() || !in.has_constant()) continue;
    const Value v = in.value_at(0);
    SignalBase* other = fresh.find_signal(s->name());
    if (other && other->is_input() && static_cast<InputBase*>(other)->has_constant() &&
        lua_literal(other->value_at(0)) == lua_literal(v))
      continue;
    add(s->name(), v);
  }
  return fields;
}

std::string trace_call(const Tracer& t) {
  std::string s = "trace{";
  for (const std::string& label : t.labels()) s += quoted(label) + ", ";  // a slow signal: as recorded
  s += "file = " + quoted(t.path()) + ", name = " + quoted(t.name()) +
       ", decimation = " + lua_literal(t.get_parameter("decimation")) + "}";
  return s;
}

}  // namespace

GraphScript graph_script(const Graph& g) {
  GraphScript out;
  std::string& s = out.text;
  s += "-- A sotvsa graph written by save(): run it in a fresh shell (dofile) to rebuild the entities,\n"
       "-- their parameters and constants, the tracers (which start their files again), periods, plugs\n"
       "-- and sinks. The graph's clock starts at tick 0.\n";
  for (const LoadedPlugin& p : PluginLoader::instance().loaded()) s += "load_plugin(" + quoted(p.name) + ")\n";
  s += "dt(" + lua_literal(Value(g.dt())) + ")\n";
  Graph scratch(g.dt());
  std::string tracers, periods, plugs, sinks, groups, boundaries;
  // Rate groups, who is in them, and the boundaries between them (which plug themselves).
  for (const RateGroup* grp : g.groups()) {
    if (grp->is_base()) continue;
    const GroupOptions& o = grp->options();
    s += "group(" + quoted(grp->name()) + ", {period = " + std::to_string(o.period) +
         ", latency = " + std::to_string(o.latency) + ", cpu = " + std::to_string(o.cpu) +
         ", priority = " + std::to_string(o.priority) + ", max_overruns = " + std::to_string(o.max_overruns) + "})\n";
  }
  for (Entity* e : g.entities()) {
    if (const auto* b = dynamic_cast<const BoundaryBase*>(e)) {
      const OutputBase* from = b->input().source();
      bool made = false;
      for (Entity* r : g.entities())
        for (const auto& sig : r->signals())
          if (sig->is_input() && static_cast<const InputBase&>(*sig).source() == &b->output()) {
            if (from) boundaries += "boundary(" + quoted(from->path()) + ", " + quoted(sig->path()) + ", " + quoted(b->name()) + ")\n";
            made = made || from;
            from = nullptr;  // one boundary: later readers are plugs from its output
          }
      if (const OutputBase* fallback = b->fallback().source(); fallback && made)
        plugs += "plug(" + quoted(fallback->path()) + ", " + quoted(b->fallback().path()) + ")\n";
      continue;
    }
    if (!e->group().is_base()) groups += "assign(" + quoted(e->name()) + ", " + quoted(e->group().name()) + ")\n";
  }
  for (Entity* e : g.entities()) {
    if (dynamic_cast<const BoundaryBase*>(e)) continue;
    if (const auto* t = dynamic_cast<const Tracer*>(e)) {
      if (t->recording()) tracers += trace_call(*t) + "\n";
      else tracers += "-- tracer " + t->name() + " was not recording: not rebuilt\n";
      continue;
    }
    Entity& fresh = scratch.create(e->class_name(), e->name());
    const std::string fields = differing_fields(*e, fresh);
    s += "new(" + quoted(e->class_name()) + ", " + quoted(e->name()) + (fields.empty() ? "" : ", {" + fields + "}") + ")\n";
    std::string made_by_commands;
    for (const auto& sig : e->signals()) {
      if (!fresh.find_signal(sig->name())) made_by_commands += " " + sig->name();
      if (!sig->is_input()) {
        if (const Tick n = static_cast<const OutputBase&>(*sig).period(); n > 1)
          periods += "period(" + quoted(sig->path()) + ", " + std::to_string(n) + ")\n";
      } else if (const OutputBase* src = static_cast<const InputBase&>(*sig).source()) {
        const auto* via = dynamic_cast<const BoundaryBase*>(&src->entity());
        if (!via || boundaries.find(quoted(sig->path()) + ", " + quoted(via->name())) == std::string::npos)
          plugs += "plug(" + quoted(src->path()) + ", " + quoted(sig->path()) + ")\n";
      }
    }
    if (!made_by_commands.empty()) {
      out.warnings.push_back(e->name() + " has signals that commands made, which the script does not replay:" +
                             made_by_commands);
      s += "-- " + out.warnings.back() + "\n";
    }
  }
  for (const SignalBase* sink : g.sinks()) sinks += "sink(" + quoted(sink->path()) + ")\n";
  s += groups + periods + boundaries + plugs + tracers + sinks;
  return out;
}

}  // namespace sotvsa::lua
