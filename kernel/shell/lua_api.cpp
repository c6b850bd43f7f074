// The Lua API. Each function parses its Lua arguments on the Lua thread, does its graph
// work inside Graph::between_ticks (so it is safe while a background run is ticking),
// then pushes its results. Proxies hold names, not pointers: a deleted entity gives a
// clear "no entity named" error instead of a dangling pointer.
#include "lua_api.hpp"

#include "graph_script.hpp"
#include "lua_guard.hpp"
#include "lua_help.hpp"
#include "lua_values.hpp"

#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/plugin.hpp"
#include "sotvsa/kernel/tracer.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <type_traits>

namespace sotvsa::lua {

namespace {

constexpr const char* kEntityMeta = "sotvsa.entity";
constexpr const char* kSignalMeta = "sotvsa.signal";
constexpr std::size_t kNameMax = 128;

struct EntityRef {
  char entity[kNameMax];
};
struct SignalRef {
  char entity[kNameMax];
  char signal[kNameMax];
};

Graph& graph_of(lua_State* L) {
  lua_getfield(L, LUA_REGISTRYINDEX, "sotvsa.graph");
  auto* g = static_cast<Graph*>(lua_touserdata(L, -1));
  lua_pop(L, 1);
  return *g;
}

void copy_name(char* dst, const std::string& src) {
  if (src.size() >= kNameMax) throw Error("name '" + src + "' is too long (max 127 characters)");
  std::memcpy(dst, src.c_str(), src.size() + 1);
}

void push_entity(lua_State* L, const std::string& name) {
  auto* ref = static_cast<EntityRef*>(lua_newuserdatauv(L, sizeof(EntityRef), 0));
  copy_name(ref->entity, name);
  luaL_setmetatable(L, kEntityMeta);
}

void push_signal(lua_State* L, const SignalBase& s) {
  auto* ref = static_cast<SignalRef*>(lua_newuserdatauv(L, sizeof(SignalRef), 0));
  copy_name(ref->entity, s.entity().name());
  copy_name(ref->signal, s.name());
  luaL_setmetatable(L, kSignalMeta);
}

EntityRef* as_entity(lua_State* L, int i) { return static_cast<EntityRef*>(luaL_testudata(L, i, kEntityMeta)); }
SignalRef* as_signal(lua_State* L, int i) { return static_cast<SignalRef*>(luaL_testudata(L, i, kSignalMeta)); }
// The proxy a metamethod was called on, or an Error (luaL_checkudata would raise a Lua
// error, a longjmp over the C++ frames of the guarded call).
EntityRef& self_entity(lua_State* L) {
  if (EntityRef* e = as_entity(L, 1)) return *e;
  throw Error("an entity's method was called on " + std::string(luaL_typename(L, 1)) + ", not an entity",
              "shell", "call it on an entity, e.g. e:help() or e.signal");
}
SignalRef& self_signal(lua_State* L) {
  if (SignalRef* s = as_signal(L, 1)) return *s;
  throw Error("a signal's method was called on " + std::string(luaL_typename(L, 1)) + ", not a signal",
              "shell", "call it on a signal, e.g. s.out(0)");
}

std::string arg_string(lua_State* L, int i, const char* fn, const char* what) {
  if (lua_type(L, i) != LUA_TSTRING)
    throw Error(std::string(fn) + ": argument " + std::to_string(i) + " (" + what + ") must be a string, got a " +
                lua_type_word(L, i));
  return lua_tostring(L, i);
}

// An entity given as a proxy or a name.
std::string entity_name_arg(lua_State* L, int i, const char* fn) {
  if (EntityRef* e = as_entity(L, i)) return e->entity;
  if (lua_type(L, i) == LUA_TSTRING) return lua_tostring(L, i);
  throw Error(std::string(fn) + ": argument " + std::to_string(i) + " must be an entity or its name, got a " +
              lua_type_word(L, i));
}

// A signal given as a proxy or as "entity.signal"; returns the path.
std::string signal_path_arg(lua_State* L, int i, const char* fn) {
  if (SignalRef* s = as_signal(L, i)) return std::string(s->entity) + "." + s->signal;
  if (lua_type(L, i) == LUA_TSTRING) return lua_tostring(L, i);
  throw Error(std::string(fn) + ": argument " + std::to_string(i) + " must be a signal (e.g. knee.tau) or its path "
              "\"knee.tau\", got a " + lua_type_word(L, i));
}

// A whole number of ticks from a double, by the kernel's own conversion to an int
// (finite, integral, within +-2^62: a cast of inf, NaN or 1e19 is undefined), or an
// Error naming the value.
Tick ticks_of_number(double d, const char* fn, const char* what) {
  Value whole;
  if (!detail::convert_value(Value(d), ValueType::Int, whole)) {
    char value[64];
    std::snprintf(value, sizeof value, "%.17g", d);
    throw Error(std::string(fn) + ": " + what + " must be a whole number of ticks (|n| <= 2^62), got " + value);
  }
  return std::get<std::int64_t>(whole);
}

Tick tick_arg(lua_State* L, int i, Tick fallback, const char* fn) {
  if (lua_isnoneornil(L, i)) return fallback;
  if (!lua_isinteger(L, i)) {
    if (lua_type(L, i) == LUA_TNUMBER) return ticks_of_number(lua_tonumber(L, i), fn, "the tick");
    throw Error(std::string(fn) + ": the tick must be an integer, got a " + std::string(lua_type_word(L, i)));
  }
  return static_cast<Tick>(lua_tointeger(L, i));
}

// Run `fn` between ticks (or now when the graph is idle).
template <class Fn>
void graph_job(Graph& g, Fn&& fn) {
  g.between_ticks(std::function<void()>(std::forward<Fn>(fn)));
}

// What read() returns, read between ticks (or now when the graph is idle).
template <class Read>
auto read_between_ticks(Graph& g, Read&& read) {
  std::invoke_result_t<Read&> value{};
  graph_job(g, [&] { value = read(); });
  return value;
}

// A list of names that prints as "a, b, c" (classes(), entities(), plugins()).
int l_names_tostring(lua_State* L) {
  std::string s;
  for (lua_Integer i = 1; i <= static_cast<lua_Integer>(lua_rawlen(L, 1)); ++i) {
    lua_rawgeti(L, 1, i);
    if (const char* n = lua_tostring(L, -1)) s += (s.empty() ? "" : ", ") + std::string(n);
    lua_pop(L, 1);
  }
  lua_pushstring(L, s.c_str());
  return 1;
}

void push_names(lua_State* L, const std::vector<std::string>& names) {
  lua_createtable(L, static_cast<int>(names.size()), 0);
  for (std::size_t i = 0; i < names.size(); ++i) {
    lua_pushstring(L, names[i].c_str());
    lua_seti(L, -2, static_cast<lua_Integer>(i + 1));
  }
  if (luaL_newmetatable(L, "sotvsa.names")) {
    lua_pushcfunction(L, guarded<l_names_tostring>);
    lua_setfield(L, -2, "__tostring");
  }
  lua_setmetatable(L, -2);
}

// ---- plugins and classes ---------------------------------------------------------------

int l_plugin_tostring(lua_State* L) {
  luaL_checktype(L, 1, LUA_TTABLE);  // a plain C function: the Lua error is safe here
  raw_field(L, 1, "name");
  raw_field(L, 1, "path");
  raw_field(L, 1, "description");
  lua_pushfstring(L, "plugin %s (%s): %s", lua_tostring(L, -3), lua_tostring(L, -2), lua_tostring(L, -1));
  return 1;
}

int l_load_plugin(lua_State* L) {
  const std::string name = arg_string(L, 1, "load_plugin", "plugin name or path");
  const LoadedPlugin& p = PluginLoader::instance().load(name);
  lua_createtable(L, 0, 3);
  lua_pushstring(L, p.name.c_str());
  lua_setfield(L, -2, "name");
  lua_pushstring(L, p.path.c_str());
  lua_setfield(L, -2, "path");
  lua_pushstring(L, p.description.c_str());
  lua_setfield(L, -2, "description");
  if (luaL_newmetatable(L, "sotvsa.plugin")) {
    lua_pushcfunction(L, guarded<l_plugin_tostring>);
    lua_setfield(L, -2, "__tostring");
  }
  lua_setmetatable(L, -2);
  return 1;
}

int l_plugins(lua_State* L) {
  std::vector<std::string> names;
  for (const auto& p : PluginLoader::instance().loaded()) names.push_back(p.name);
  push_names(L, names);
  return 1;
}

int l_classes(lua_State* L) {
  std::vector<std::string> names;
  for (const EntityClass* c : EntityFactory::instance().classes()) names.push_back(c->name);
  push_names(L, names);
  return 1;
}

// ---- entities ---------------------------------------------------------------------------

void set_parameters_from_table(lua_State* L, int table, Graph& g, const std::string& entity) {
  std::vector<std::pair<std::string, Value>> params;
  lua_pushnil(L);
  while (lua_next(L, table) != 0) {
    if (lua_type(L, -2) != LUA_TSTRING) {
      lua_pop(L, 2);
      throw Error("new: the parameter table must map names to values, e.g. {k = 2}");
    }
    std::string key = lua_tostring(L, -2);
    params.emplace_back(key, to_value(L, -1, ("parameter " + key).c_str()));
    lua_pop(L, 1);
  }
  graph_job(g, [&] {
    Entity& e = g.entity(entity);
    // A Lua table has no order: apply parameters in the order the entity declares them
    // (e.g. free_flyer before urdf), then input constants.
    auto rank = [&](const std::string& key) {
      const auto& ps = e.parameters();
      for (std::size_t i = 0; i < ps.size(); ++i)
        if (ps[i].name == key) return i;
      return ps.size();
    };
    std::stable_sort(params.begin(), params.end(), [&](const auto& a, const auto& b) { return rank(a.first) < rank(b.first); });
    for (const auto& [key, value] : params) {
      if (e.find_parameter(key)) e.set_parameter(key, value);
      else if (SignalBase* s = e.find_signal(key); s && s->is_input()) g.set_constant(*s, value);
      else e.set_parameter(key, value);  // throws: lists the parameters
    }
  });
}

int l_new(lua_State* L) {
  const std::string cls = arg_string(L, 1, "new", "entity class");
  const std::string name = arg_string(L, 2, "new", "instance name");
  if (name.size() >= kNameMax) throw Error("new: the name '" + name + "' is too long");
  Graph& g = graph_of(L);
  graph_job(g, [&] { g.create(cls, name); });
  if (lua_type(L, 3) == LUA_TTABLE) {
    try {
      set_parameters_from_table(L, 3, g, name);
    } catch (...) {
      graph_job(g, [&] { g.remove(name); });  // do not leave a half-configured entity
      throw;
    }
  } else if (!lua_isnoneornil(L, 3)) {
    throw Error("new: argument 3 must be a table of parameters, e.g. {k = 2}, got a " +
                std::string(lua_type_word(L, 3)));
  }
  push_entity(L, name);
  return 1;
}

int l_get(lua_State* L) {
  const std::string name = entity_name_arg(L, 1, "get");
  Graph& g = graph_of(L);
  graph_job(g, [&] { g.entity(name); });
  push_entity(L, name);
  return 1;
}

// Who reads an entity's signals: the inputs plugged to its outputs and the tracers
// recording them (open ones write nan in those columns once it is gone).
struct Readers {
  std::vector<std::string> inputs;   // "vsa.motor_accel <- bank.motor_accel"
  std::vector<std::string> traced;   // "trace_x records bank.tau_pred into x.csv"
  bool any() const { return !inputs.empty() || !traced.empty(); }
};

Readers readers_of(const Graph& g, const Entity& victim) {
  Readers r;
  for (Entity* e : g.entities()) {
    if (e == &victim) continue;
    for (const auto& s : e->signals())
      if (s->is_input())
        if (const OutputBase* src = static_cast<const InputBase&>(*s).source(); src && &src->entity() == &victim)
          r.inputs.push_back(s->path() + " <- " + src->path());
    if (auto* t = dynamic_cast<const Tracer*>(e); t && t->recording())
      for (const SignalBase* s : t->recorded())
        if (&s->entity() == &victim) r.traced.push_back(t->name() + " records " + s->path() + " into " + t->path());
  }
  return r;
}

std::string joined(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : ", ") + i;
  return s;
}

// delete(entity [, force]): during a background run, deleting an entity others read
// from is refused (its readers fall back to their defaults mid-run: the bank's deletion
// zeroed the motor commands) unless forced; otherwise what happens to them is said.
int l_delete(lua_State* L) {
  const std::string name = entity_name_arg(L, 1, "delete");
  const bool force = lua_toboolean(L, 2);
  Graph& g = graph_of(L);
  Readers readers;
  graph_job(g, [&] {
    Entity& victim = g.entity(name);
    readers = readers_of(g, victim);
    if (readers.any() && g.running() && !force) {
      std::string what;
      if (!readers.inputs.empty())
        what += "its outputs feed " + joined(readers.inputs) + " (they would fall back to their defaults, or be unset)";
      if (!readers.traced.empty()) what += std::string(what.empty() ? "" : "; ") + joined(readers.traced);
      throw Error("delete: cannot delete " + name + " while the graph runs: " + what, name,
                  "stop() first, unplug those inputs, or delete(" + name + ", true) to delete it anyway");
    }
    g.remove(name);
  });
  if (!readers.traced.empty())
    std::fprintf(stderr, "delete: %s was traced: %s; those columns are nan from now on\n", name.c_str(),
                 joined(readers.traced).c_str());
  if (!readers.inputs.empty() && g.running())
    std::fprintf(stderr, "delete: %s fed %s; those inputs are back to their defaults (or unset)\n", name.c_str(),
                 joined(readers.inputs).c_str());
  std::fflush(stderr);
  return 0;
}

int l_entities(lua_State* L) {
  Graph& g = graph_of(L);
  std::vector<std::string> names;
  graph_job(g, [&] {
    for (Entity* e : g.entities()) names.push_back(e->name());
  });
  push_names(L, names);
  return 1;
}

// E.name -> the entity proxy
int l_entities_index(lua_State* L) {
  const std::string name = arg_string(L, 2, "E", "entity name");
  Graph& g = graph_of(L);
  const bool found = read_between_ticks(g, [&] { return g.find(name) != nullptr; });
  if (!found) {
    lua_pushnil(L);
    return 1;
  }
  push_entity(L, name);
  return 1;
}

// ---- wiring -----------------------------------------------------------------------------

int l_plug(lua_State* L) {
  const std::string from = signal_path_arg(L, 1, "plug");
  const std::string to = signal_path_arg(L, 2, "plug");
  Graph& g = graph_of(L);
  graph_job(g, [&] { g.plug(from, to); });
  return 0;
}

// The signal named by argument i (a path or a signal), acted on between two ticks:
// op(graph, signal).
template <class Op>
void on_signal_arg(lua_State* L, int i, const char* fn, Op op) {
  const std::string path = signal_path_arg(L, i, fn);
  Graph& g = graph_of(L);
  graph_job(g, [&] { op(g, g.signal(path)); });
}

int l_unplug(lua_State* L) {
  on_signal_arg(L, 1, "unplug", [](Graph& g, SignalBase& in) { g.unplug(in); });
  return 0;
}

int l_set(lua_State* L) {
  const std::string in = signal_path_arg(L, 1, "set");
  const Value v = to_value(L, 2, "set: the value");
  Graph& g = graph_of(L);
  graph_job(g, [&] { g.set_constant(g.signal(in), v); });
  return 0;
}

int l_sink(lua_State* L) {
  for (int i = 1; i <= lua_gettop(L); ++i)
    on_signal_arg(L, i, "sink", [](Graph& g, SignalBase& s) { g.add_sink(s); });
  return 0;
}

int l_unsink(lua_State* L) {
  on_signal_arg(L, 1, "unsink", [](Graph& g, SignalBase& s) { g.remove_sink(s); });
  return 0;
}

// sinks(): the paths of the signals evaluated every tick, in their order.
int l_sinks(lua_State* L) {
  Graph& g = graph_of(L);
  std::vector<std::string> paths;
  graph_job(g, [&] {
    for (const SignalBase* sink : g.sinks()) paths.push_back(sink->path());
  });
  push_names(L, paths);
  return 1;
}

// period(entity or output, ticks): update every `ticks` base ticks, hold in between
// (zero-order hold), e.g. period(sot, 50) runs a whole-body stage at 200 Hz under 10 kHz.
int l_period(lua_State* L) {
  Graph& g = graph_of(L);
  const Tick n = tick_arg(L, 2, 0, "period");
  std::vector<std::string> paths;
  if (as_signal(L, 1) || lua_type(L, 1) == LUA_TSTRING) {
    const std::string path = signal_path_arg(L, 1, "period");
    if (path.find('.') != std::string::npos) paths.push_back(path);
    else paths.push_back(path + ".*");  // an entity name
  } else {
    paths.push_back(entity_name_arg(L, 1, "period") + ".*");
  }
  graph_job(g, [&] {
    for (const auto& p : paths) {
      if (p.size() > 2 && p.compare(p.size() - 2, 2, ".*") == 0) {
        for (const auto& s : g.entity(p.substr(0, p.size() - 2)).signals())
          if (!s->is_input()) static_cast<OutputBase&>(*s).set_period(n);
      } else {
        SignalBase& s = g.signal(p);
        if (s.is_input()) throw Error("period applies to outputs; " + p + " is an input", p);
        static_cast<OutputBase&>(s).set_period(n);
      }
    }
  });
  return 0;
}

// ---- running ----------------------------------------------------------------------------

struct RunRequest {
  Tick ticks = 0;
  RunOptions options;
  bool progress = false;
};

double number_field(lua_State* L, int table, const char* key, double fallback, bool* present = nullptr) {
  raw_field(L, table, key);
  double v = fallback;
  const int type = lua_type(L, -1);
  if (type == LUA_TNUMBER) v = lua_tonumber(L, -1);
  else if (type != LUA_TNIL) {
    lua_pop(L, 1);
    throw Error(std::string("the field '") + key + "' must be a number");
  }
  if (present) *present = type == LUA_TNUMBER;
  lua_pop(L, 1);
  return v;
}

bool bool_field(lua_State* L, int table, const char* key, bool fallback) {
  raw_field(L, table, key);
  bool v = fallback;
  if (lua_type(L, -1) == LUA_TBOOLEAN) v = lua_toboolean(L, -1);
  else if (!lua_isnil(L, -1)) {
    lua_pop(L, 1);
    throw Error(std::string("the field '") + key + "' must be true or false");
  }
  lua_pop(L, 1);
  return v;
}

// ---- rate groups -------------------------------------------------------------------------

int l_group_tostring(lua_State* L) {
  luaL_checktype(L, 1, LUA_TTABLE);  // a plain C function: the Lua error is safe here
  raw_field(L, 1, "name");
  raw_field(L, 1, "period");
  raw_field(L, 1, "latency");
  lua_pushfstring(L, "group %s: every %s ticks, latency %s", lua_tostring(L, -3), lua_tostring(L, -2),
                  lua_tostring(L, -1));
  return 1;
}

// A group as a table: {name, period, latency, cpu, priority, max_overruns}; prints as
// "group wholebody: every 10 ticks, latency 10".
void push_group(lua_State* L, const RateGroup& grp) {
  lua_createtable(L, 0, 6);
  lua_pushstring(L, grp.name().c_str());
  lua_setfield(L, -2, "name");
  const std::pair<const char*, long long> fields[] = {{"period", grp.period()},
                                                      {"latency", grp.latency()},
                                                      {"cpu", grp.options().cpu},
                                                      {"priority", grp.options().priority},
                                                      {"max_overruns", grp.options().max_overruns}};
  for (const auto& [k, v] : fields) {
    lua_pushinteger(L, static_cast<lua_Integer>(v));
    lua_setfield(L, -2, k);
  }
  if (luaL_newmetatable(L, "sotvsa.group")) {
    lua_pushcfunction(L, guarded<l_group_tostring>);
    lua_setfield(L, -2, "__tostring");
  }
  lua_setmetatable(L, -2);
}

// group(name, {period = 10, latency = 10, cpu = 1, priority = 80, max_overruns = 0}):
// a rate group (rate_group.hpp); group(name) describes an existing one.
int l_group(lua_State* L) {
  Graph& g = graph_of(L);
  const std::string name = arg_string(L, 1, "group", "group name");
  if (lua_isnoneornil(L, 2)) {
    push_group(L, g.group(name));
    return 1;
  }
  if (lua_type(L, 2) != LUA_TTABLE)
    throw Error("group: the options must be a table, e.g. group(\"wholebody\", {period = 10})");
  GroupOptions o;
  bool has_period = false;
  o.period = ticks_of_number(number_field(L, 2, "period", 0, &has_period), "group", "period");
  if (!has_period) throw Error("group: give the period in base ticks, e.g. group(\"" + name + "\", {period = 10})");
  o.latency = ticks_of_number(number_field(L, 2, "latency", 0), "group", "latency");
  o.cpu = static_cast<int>(ticks_of_number(number_field(L, 2, "cpu", -1), "group", "cpu"));
  o.priority = static_cast<int>(ticks_of_number(number_field(L, 2, "priority", 0), "group", "priority"));
  o.max_overruns = static_cast<int>(ticks_of_number(number_field(L, 2, "max_overruns", 0), "group", "max_overruns"));
  const RateGroup* made = nullptr;
  graph_job(g, [&] { made = &g.add_group(name, o); });
  push_group(L, *made);
  return 1;
}

// groups(): the group names, base first.
int l_groups(lua_State* L) {
  std::vector<std::string> names;
  for (const RateGroup* grp : graph_of(L).groups()) names.push_back(grp->name());
  push_names(L, names);
  return 1;
}

// assign(entity or {entities}, "group" [, {boundaries = true}]): tick them in that group;
// with boundaries, every plug that then crosses groups becomes a boundary (returned).
int l_assign(lua_State* L) {
  Graph& g = graph_of(L);
  const std::string group = arg_string(L, 2, "assign", "group name");
  std::vector<std::string> names;
  if (lua_type(L, 1) == LUA_TTABLE && !as_entity(L, 1)) {
    const lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, 1));
    for (lua_Integer i = 1; i <= n; ++i) {
      lua_rawgeti(L, 1, i);
      names.push_back(entity_name_arg(L, lua_gettop(L), "assign"));
      lua_pop(L, 1);
    }
  } else {
    names.push_back(entity_name_arg(L, 1, "assign"));
  }
  bool cut = false;
  if (!lua_isnoneornil(L, 3)) {
    if (lua_type(L, 3) != LUA_TTABLE) throw Error("assign: the options must be a table, e.g. {boundaries = true}");
    cut = bool_field(L, 3, "boundaries", false);
  }
  std::vector<std::string> made;
  graph_job(g, [&] {
    RateGroup& grp = g.group(group);
    std::vector<Entity*> es;
    for (const auto& n : names) es.push_back(&g.entity(n));
    if (!cut) {
      for (Entity* e : es) g.assign(*e, grp);
      return;
    }
    for (BoundaryBase* b : g.assign_with_boundaries(es, grp)) made.push_back(b->name());
  });
  lua_createtable(L, static_cast<int>(made.size()), 0);
  for (std::size_t i = 0; i < made.size(); ++i) {
    push_entity(L, made[i]);
    lua_rawseti(L, -2, static_cast<lua_Integer>(i + 1));
  }
  return 1;
}

// boundary(from, to [, name]): carry an output of one group into an input of another;
// boundary(from, "group" [, name]): into that group, its output plugged later (a
// Sequencer's plug, a tracer).
int l_boundary(lua_State* L) {
  Graph& g = graph_of(L);
  const std::string from = signal_path_arg(L, 1, "boundary");
  const bool into_group = lua_type(L, 2) == LUA_TSTRING && std::string(lua_tostring(L, 2)).find('.') == std::string::npos;
  const std::string to = into_group ? std::string(lua_tostring(L, 2)) : signal_path_arg(L, 2, "boundary");
  const std::string name = lua_isnoneornil(L, 3) ? "" : arg_string(L, 3, "boundary", "boundary name");
  std::string made;
  graph_job(g, [&] {
    made = into_group ? g.add_boundary(g.signal(from), g.group(to), name).name()
                      : g.add_boundary(g.signal(from), g.signal(to), name).name();
  });
  push_entity(L, made);
  return 1;
}

RunRequest run_request(lua_State* L, const char* fn, Graph& g) {
  RunRequest r;
  if (lua_type(L, 1) == LUA_TNUMBER) {  // run(n)
    r.ticks = tick_arg(L, 1, 0, fn);
    if (r.ticks < 0) throw Error(std::string(fn) + ": cannot run a negative number of ticks (" + std::to_string(r.ticks) + ")");
    return r;
  }
  if (lua_type(L, 1) != LUA_TTABLE)
    throw Error(std::string(fn) + " takes a number of ticks or a table, e.g. " + fn + "{seconds = 0.5}");
  bool has_ticks = false, has_seconds = false;
  const double ticks = number_field(L, 1, "ticks", 0, &has_ticks);
  const double seconds = number_field(L, 1, "seconds", 0, &has_seconds);
  if (has_ticks == has_seconds)
    throw Error(std::string(fn) + " needs exactly one of ticks = N or seconds = S");
  r.ticks = has_ticks ? ticks_of_number(ticks, fn, "ticks") : ticks_of_number(std::round(seconds / g.dt()), fn, "seconds / dt");
  if (r.ticks < 0) throw Error(std::string(fn) + ": cannot run a negative number of ticks (" + std::to_string(r.ticks) + ")");
  r.options.realtime = bool_field(L, 1, "realtime", false);
  r.options.spin_us = number_field(L, 1, "spin_us", r.options.spin_us);
  // a paced run's thread: cpu = 0, priority = 90 (SCHED_FIFO), lock_memory = true
  r.options.cpu = static_cast<int>(ticks_of_number(number_field(L, 1, "cpu", -1), fn, "cpu"));
  r.options.priority = static_cast<int>(ticks_of_number(number_field(L, 1, "priority", 0), fn, "priority"));
  r.options.lock_memory = bool_field(L, 1, "lock_memory", false);
  // helper threads for work shared inside a tick (the MPC bank), helper_cpu: the first's CPU
  r.options.helpers = static_cast<int>(ticks_of_number(number_field(L, 1, "helpers", 0), fn, "helpers"));
  r.options.helper_cpu = static_cast<int>(ticks_of_number(number_field(L, 1, "helper_cpu", -1), fn, "helper_cpu"));
  raw_field(L, 1, "threads");  // rate groups on their own threads (default: when paced)
  if (!lua_isnil(L, -1)) {
    const bool on = lua_toboolean(L, -1);
    if (!lua_isboolean(L, -1)) {
      lua_pop(L, 1);
      throw Error(std::string(fn) + ": threads must be true or false (the rate groups on their own threads)");
    }
    r.options.group_threads = on ? RunOptions::GroupThreads::threads : RunOptions::GroupThreads::inline_;
  }
  lua_pop(L, 1);
  r.progress = bool_field(L, 1, "progress", true) && isatty(STDERR_FILENO) && r.ticks >= 20000;
  return r;
}

int l_stats_tostring(lua_State* L) {
  luaL_checktype(L, 1, LUA_TTABLE);  // a plain C function: the Lua error is safe here
  raw_field(L, 1, "summary");
  return 1;
}

void push_stats(lua_State* L, const RunStats& s) {
  lua_createtable(L, 0, 10);
  auto set = [L](const char* k, double v) {
    lua_pushnumber(L, v);
    lua_setfield(L, -2, k);
  };
  lua_pushinteger(L, s.ticks);
  lua_setfield(L, -2, "ticks");
  set("wall_s", s.wall_s);
  set("compute_mean_us", s.compute.mean());
  set("compute_p99_us", s.compute.percentile(99));
  set("compute_max_us", s.compute.max_us);
  auto count = [&](const char* k, std::uint64_t v) {
    lua_pushinteger(L, static_cast<lua_Integer>(v));
    lua_setfield(L, -2, k);
  };
  // A histogram as the list of its non-empty bins, {lower_us, upper_us, count} each, and
  // the ticks beyond its range (over 10 s) as `overflow`.
  auto histogram = [&](const char* k, const LatencyHistogram& h) {
    lua_newtable(L);
    lua_Integer row = 0;
    for (int i = 0; i < LatencyHistogram::kBins; ++i) {
      if (h.bins[static_cast<std::size_t>(i)] == 0) continue;
      lua_createtable(L, 3, 0);
      lua_pushnumber(L, LatencyHistogram::lower_edge(i));
      lua_rawseti(L, -2, 1);
      lua_pushnumber(L, LatencyHistogram::lower_edge(i + 1));
      lua_rawseti(L, -2, 2);
      lua_pushinteger(L, static_cast<lua_Integer>(h.bins[static_cast<std::size_t>(i)]));
      lua_rawseti(L, -2, 3);
      lua_rawseti(L, -2, ++row);
    }
    lua_pushinteger(L, static_cast<lua_Integer>(h.overflow));
    lua_setfield(L, -2, "overflow");
    lua_setfield(L, -2, k);
  };
  // <what>_mean_us, _p99_us, _max_us and _histogram of a histogram
  auto latency = [&](const std::string& what, const LatencyHistogram& h) {
    set((what + "_mean_us").c_str(), h.mean());
    set((what + "_p99_us").c_str(), h.percentile(99));
    set((what + "_max_us").c_str(), h.max_us);
    histogram((what + "_histogram").c_str(), h);
  };
  histogram("compute_histogram", s.compute);
  lua_pushinteger(L, static_cast<lua_Integer>(s.worst_tick));
  lua_setfield(L, -2, "worst_tick");
  count("page_faults", s.page_faults);
  if (s.realtime) {
    latency("jitter", s.jitter);
    count("deadline_misses", s.deadline_misses);
    count("late_ticks", s.late_ticks);
    count("compute_overruns", s.compute_overruns);
  }
  // Work shared with the run's helpers: stats.work_share = {jobs, items, helper_items, waits, wait_max_us}.
  lua_createtable(L, 0, 5);
  count("jobs", s.work_share.jobs);
  count("items", s.work_share.items);
  count("helper_items", s.work_share.helper_items);
  count("waits", s.work_share.waits);
  set("wait_max_us", s.work_share.wait_max_us);
  lua_setfield(L, -2, "work_share");
  // The rate groups: stats.groups.wholebody = {ticks, overruns, skipped, compute_*, ...}.
  lua_createtable(L, 0, static_cast<int>(s.groups.size()));
  for (const GroupStats& gs : s.groups) {
    lua_createtable(L, 0, 14);
    lua_pushinteger(L, static_cast<lua_Integer>(gs.period));
    lua_setfield(L, -2, "period");
    lua_pushinteger(L, static_cast<lua_Integer>(gs.latency));
    lua_setfield(L, -2, "latency");
    count("ticks", gs.ticks);
    count("overruns", gs.overruns);
    count("compute_overruns", gs.compute_overruns);
    count("skipped", gs.skipped);
    count("waits", gs.waits);
    count("safe_mode_entries", gs.safe_mode_entries);
    latency("compute", gs.compute);
    if (gs.threaded) latency("jitter", gs.jitter);
    lua_pushinteger(L, static_cast<lua_Integer>(gs.worst_tick));
    lua_setfield(L, -2, "worst_tick");
    lua_pushinteger(L, static_cast<lua_Integer>(gs.first_overrun_tick));
    lua_setfield(L, -2, "first_overrun_tick");
    lua_pushinteger(L, static_cast<lua_Integer>(gs.last_overrun_tick));
    lua_setfield(L, -2, "last_overrun_tick");
    lua_pushboolean(L, gs.threaded);
    lua_setfield(L, -2, "threaded");
    lua_setfield(L, -2, gs.name.c_str());
  }
  lua_setfield(L, -2, "groups");
  lua_pushboolean(L, s.reproducible);
  lua_setfield(L, -2, "reproducible");
  lua_pushstring(L, s.summary().c_str());
  lua_setfield(L, -2, "summary");
  if (luaL_newmetatable(L, "sotvsa.stats")) {  // prints as its summary
    lua_pushcfunction(L, guarded<l_stats_tostring>);
    lua_setfield(L, -2, "__tostring");
  }
  lua_setmetatable(L, -2);
}

// A run stopped by Ctrl-C (or SIGTERM): the error is its statistics table, on top of
// the stack, so what ran is not lost (pcall(run, ...) returns them; the shell prints
// their summary). Returns kRaiseTop.
int raise_interrupted(lua_State* L, Graph& g, Tick ran, const std::string& of_requested) {
  lua_pushboolean(L, 1);
  lua_setfield(L, -2, "interrupted");
  raw_field(L, -1, "summary");
  const std::string stats = lua_tostring(L, -1);
  lua_pop(L, 1);
  luaL_where(L, 1);
  const std::string where = lua_tostring(L, -1);
  lua_pop(L, 1);
  const std::string summary = where + "run interrupted at tick " + std::to_string(g.now()) + " after " +
                              std::to_string(ran) + of_requested + " ticks: " + stats +
                              " (the graph and its traces are kept; run again to go on)";
  lua_pushstring(L, summary.c_str());
  lua_setfield(L, -2, "summary");
  // The interrupt's hook would raise again inside the error handler: this error is it.
  lua_sethook(L, nullptr, 0, 0);
  return kRaiseTop;
}

int l_run(lua_State* L) {
  Graph& g = graph_of(L);
  RunRequest r = run_request(L, "run", g);
  if (r.progress) {
    r.options.progress_every = std::max<Tick>(1, r.ticks / 100);
    r.options.progress = [](Tick done, Tick total) {
      const int width = 40;
      const int filled = static_cast<int>(width * done / std::max<Tick>(total, 1));
      std::fprintf(stderr, "\r[%.*s%*s] %3d%%", filled, "########################################", width - filled, "",
                   static_cast<int>(100 * done / std::max<Tick>(total, 1)));
      if (done == total) std::fputc('\n', stderr);
      std::fflush(stderr);
    };
  }
  const RunStats stats = g.run(r.ticks, r.options);
  push_stats(L, stats);
  // A foreground run ends early only when stopped (Ctrl-C, SIGTERM; an error throws).
  if (stats.ticks == r.ticks) return 1;
  return raise_interrupted(L, g, stats.ticks, " of " + std::to_string(r.ticks));
}

int l_start(lua_State* L) {
  Graph& g = graph_of(L);
  RunRequest r = run_request(L, "start", g);
  if (lua_type(L, 1) == LUA_TTABLE) {
    raw_field(L, 1, "realtime");
    if (lua_isnil(L, -1)) r.options.realtime = true;  // start{} defaults to real time
    lua_pop(L, 1);
  }
  g.start(r.ticks, r.options);
  return 0;
}

// A background run that ended on an error makes stop() and wait() raise it.
void check_background_error(Graph& g) {
  const std::string error = g.last_run_error();
  if (!error.empty())
    throw Error("the background run stopped on an error at tick " + std::to_string(g.now()) + ": " + error, "run",
                "fix the cause and start{} again; the graph and its recorded data are kept");
}

int l_stop(lua_State* L) {
  Graph& g = graph_of(L);
  g.stop();
  check_background_error(g);
  push_stats(L, g.last_run_stats());
  return 1;
}

int l_wait(lua_State* L) {
  Graph& g = graph_of(L);
  while (g.running()) usleep(1000);
  g.stop();  // joins the finished thread
  check_background_error(g);
  const RunStats stats = g.last_run_stats();
  push_stats(L, stats);
  // Ctrl-C while waiting stopped the run and armed the interrupt hook (the only hook the
  // shell sets): raise the statistics as run{} does, instead of a bare "interrupted".
  if (lua_gethook(L) != nullptr) return raise_interrupted(L, g, stats.ticks, "");
  return 1;
}

int l_running(lua_State* L) {
  lua_pushboolean(L, graph_of(L).running());
  return 1;
}

int l_now(lua_State* L) {
  Graph& g = graph_of(L);
  lua_pushinteger(L, read_between_ticks(g, [&] { return g.now(); }));
  return 1;
}

int l_time(lua_State* L) {
  Graph& g = graph_of(L);
  lua_pushnumber(L, read_between_ticks(g, [&] { return g.time(); }));
  return 1;
}

int l_dt(lua_State* L) {
  Graph& g = graph_of(L);
  if (!lua_isnoneornil(L, 1)) {
    if (lua_type(L, 1) != LUA_TNUMBER) throw Error("dt: the base period must be a number of seconds");
    g.set_dt(lua_tonumber(L, 1));
  }
  lua_pushnumber(L, g.dt());
  return 1;
}

// ---- tracing, export, profiling ----------------------------------------------------------

// trace{"a.out", b.y, file = "out.csv", name = "tracer", decimation = 1}
int l_trace(lua_State* L) {
  if (lua_type(L, 1) != LUA_TTABLE)
    throw Error("trace takes a table: trace{knee.tau, \"knee.K\", file = \"knee.csv\"}");
  Graph& g = graph_of(L);
  std::vector<std::string> paths;
  for (lua_Integer i = 1; i <= static_cast<lua_Integer>(lua_rawlen(L, 1)); ++i) {
    lua_rawgeti(L, 1, i);
    paths.push_back(signal_path_arg(L, lua_gettop(L), "trace"));
    lua_pop(L, 1);
  }
  raw_field(L, 1, "file");
  if (lua_type(L, -1) != LUA_TSTRING) throw Error("trace: give the CSV file, e.g. file = \"out.csv\"");
  const std::string file = lua_tostring(L, -1);
  lua_pop(L, 1);
  raw_field(L, 1, "name");
  // default: one tracer per file, named after it ("out/knee.csv" -> trace_knee)
  std::string name;
  if (lua_type(L, -1) == LUA_TSTRING) name = lua_tostring(L, -1);
  else {
    std::string stem = file.substr(file.find_last_of('/') + 1);
    stem = stem.substr(0, stem.find('.'));
    name = "trace_";
    for (char c : stem) name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  }
  lua_pop(L, 1);
  const Tick decimation = ticks_of_number(number_field(L, 1, "decimation", 1), "trace", "decimation");
  const bool replace = bool_field(L, 1, "replace", false);
  if (decimation < 1) throw Error("trace: decimation must be at least 1 (every tick), got " + std::to_string(decimation));
  // Everything that can be refused is checked before an existing tracer of this name is
  // replaced: its recording is not lost to a bad argument.
  const std::string folder = file.find('/') == std::string::npos ? "." : file.substr(0, file.find_last_of('/') + 1);
  if (::access(folder.c_str(), W_OK) != 0 || (::access(file.c_str(), F_OK) == 0 && ::access(file.c_str(), W_OK) != 0))
    throw Error("trace: cannot write " + file + " (" + std::strerror(errno) + ")", "trace",
                "create the folder first, or give another file = ...");
  graph_job(g, [&] {
    for (const auto& p : paths) g.signal(p);  // every path is checked before anything changes
    Entity* existing = g.find(name);
    if (existing && !dynamic_cast<Tracer*>(existing))
      throw Error("'" + name + "' is a " + existing->class_name() + ", not a tracer", "trace", "give another name = ...");
    for (Entity* e : g.entities())
      if (auto* other = dynamic_cast<Tracer*>(e); other && other != existing && other->path() == file)
        throw Error("tracer " + other->name() + " already writes " + file + " (two tracers would overwrite each other)",
                    "trace", "give another file = ..., or name = \"" + other->name() + "\", replace = true to replace it");
    if (existing && !replace) {
      std::string recorded;
      for (const SignalBase* sig : static_cast<Tracer*>(existing)->recorded())
        recorded += (recorded.empty() ? "" : ", ") + sig->path();
      throw Error("tracer " + name + " already records " + (recorded.empty() ? "nothing" : recorded) + " into " +
                      static_cast<Tracer*>(existing)->path() + "; a second trace{} would replace it and lose its columns",
                  "trace", "list every signal in one trace{...}, give another file = ... or name = ..., or "
                  "replace = true to start " + file + " again with these signals only");
    }
    if (existing) g.remove(name);  // replace = true: new columns, new file
    Tracer* tracer = &g.add<Tracer>(name);
    try {
      tracer->set_parameter("decimation", Value(std::int64_t{decimation}));
      // A signal another rate group computes is recorded as the tracer's group sees it,
      // through a boundary (one per signal), in a column named after the signal.
      for (const auto& p : paths) {
        SignalBase& sig = g.signal(p);
        RateGroup& here = tracer->group();
        if (&g.group_of(sig) == &here) {
          tracer->record(sig);
          continue;
        }
        SignalBase* carried = sig.is_input() ? static_cast<InputBase&>(sig).source() : &sig;
        if (!carried)
          throw Error("trace: " + p + " is a constant input of rate group '" + g.group_of(sig).name() + "'", "trace",
                      "record the constant's entity's outputs instead");
        tracer->record(g.add_boundary(*carried, here).output(), p);
      }
      tracer->open(file);
    } catch (...) {
      g.remove(name);  // no half-built tracer left behind
      throw;
    }
  });
  push_entity(L, name);
  return 1;
}

// records(tracer): the paths it records, in column order.
int l_records(lua_State* L) {
  const std::string name = entity_name_arg(L, 1, "records");
  Graph& g = graph_of(L);
  std::vector<std::string> paths;
  graph_job(g, [&] {
    const auto* t = dynamic_cast<const Tracer*>(&g.entity(name));
    if (!t) throw Error("records: " + name + " is a " + g.entity(name).class_name() + ", not a tracer", "records",
                        "give a tracer, e.g. the entity trace{} returned");
    paths = t->labels();
  });
  push_names(L, paths);
  return 1;
}

// save("graph.lua"): a script that rebuilds this graph (graph_script.hpp).
int l_save(lua_State* L) {
  const std::string path = arg_string(L, 1, "save", "file to write");
  Graph& g = graph_of(L);
  const GraphScript script = read_between_ticks(g, [&] { return graph_script(g); });
  std::ofstream file(path);
  file << script.text;
  file.close();
  if (!file) throw Error("save: cannot write " + path, "save", "check that the folder exists and is writable");
  for (const std::string& w : script.warnings) std::fprintf(stderr, "save: %s\n", w.c_str());
  std::printf("save: wrote %s (dofile it in a fresh shell to rebuild the graph)\n", path.c_str());
  std::fflush(stdout);
  return 0;
}

// Run a program with these arguments, found on PATH, without a shell (a path may hold
// any character); true if it exited with status 0.
bool run_program(const std::vector<std::string>& words) {
  std::vector<char*> argv;
  for (const std::string& w : words) argv.push_back(const_cast<char*>(w.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return false;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return false;
  }
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

// What dot(path) can write: Graphviz text, or a picture rendered by the dot program.
constexpr const char* kDotText[] = {"dot", "gv"};
constexpr const char* kDotPictures[] = {"png", "svg", "pdf", "jpg", "jpeg", "gif", "ps"};

// dot(): the graph's Graphviz text. dot(path): writes it (path.dot, .gv) or renders it
// (path.png, .svg, ...), prints the path written and returns nothing: the text, 2282
// lines for balance, is not the shell's to print.
int l_dot(lua_State* L) {
  Graph& g = graph_of(L);
  const std::string dot = read_between_ticks(g, [&] { return g.to_dot(); });
  if (lua_isnoneornil(L, 1)) {
    lua_pushstring(L, dot.c_str());
    return 1;
  }
  const std::string path = arg_string(L, 1, "dot", "file to write");
  const auto slash = path.find_last_of('/');
  const auto point = path.find_last_of('.');
  const std::string ext = point == std::string::npos || (slash != std::string::npos && point < slash) ? "" : path.substr(point + 1);
  const auto in = [&](const auto& list) { return std::find(std::begin(list), std::end(list), ext) != std::end(list); };
  const bool render = in(kDotPictures);
  if (!render && !in(kDotText)) {
    std::string known;
    for (const char* e : kDotText) known += std::string(known.empty() ? "" : ", ") + "." + e;
    for (const char* e : kDotPictures) known += std::string(", .") + e;
    throw Error("dot: cannot tell what to write from " + (ext.empty() ? "a file with no extension" : "'." + ext + "'") +
                    " (" + path + ")",
                "dot", "end the file name with one of " + known);
  }
  const std::string dot_path = render ? path + ".dot" : path;
  std::ofstream file(dot_path);
  file << dot;
  file.close();
  if (!file) throw Error("dot: cannot write " + dot_path, "dot", "check that the folder exists and is writable");
  // A relative path starting with '-' would read as an option to dot: "./" first.
  const auto not_an_option = [](const std::string& p) { return p.starts_with('-') ? "./" + p : p; };
  if (render && !run_program({"dot", "-T" + ext, not_an_option(dot_path), "-o" + not_an_option(path)}))
    throw Error("dot: could not render " + path + " (is graphviz installed?); the graph is in " + dot_path);
  std::printf("dot: wrote %s\n", path.c_str());
  std::fflush(stdout);
  return 0;
}

int l_profile(lua_State* L) {
  Graph& g = graph_of(L);
  if (lua_type(L, 1) == LUA_TBOOLEAN) {
    const bool on = lua_toboolean(L, 1);
    graph_job(g, [&] {
      g.reset_profile();
      g.set_profiling(on);
    });
    return 0;
  }
  lua_pushstring(L, read_between_ticks(g, [&] { return g.profile_report(); }).c_str());
  return 1;
}

int l_help(lua_State* L) {
  Graph& g = graph_of(L);
  std::string text;
  if (lua_isnoneornil(L, 1)) text = general_help();
  else if (EntityRef* e = as_entity(L, 1)) graph_job(g, [&] { text = entity_help(g.entity(e->entity)); });
  else if (SignalRef* s = as_signal(L, 1))
    graph_job(g, [&] { text = signal_help(g.entity(s->entity).signal(s->signal)); });
  else if (lua_type(L, 1) == LUA_TSTRING) {
    const std::string what = lua_tostring(L, 1);
    graph_job(g, [&] { text = name_help(g, what); });
  } else if (lua_type(L, 1) == LUA_TFUNCTION) {
    text = general_help();
  } else {
    throw Error("help: give an entity, a signal, a class name or nothing");
  }
  std::fputs(text.c_str(), stdout);
  std::fflush(stdout);
  return 0;
}

// ---- entity proxy ------------------------------------------------------------------------

int l_command_call(lua_State* L) {
  const std::string entity = lua_tostring(L, lua_upvalueindex(1));
  const std::string command = lua_tostring(L, lua_upvalueindex(2));
  int first = 1;
  if (EntityRef* self = as_entity(L, 1); self && entity == self->entity) first = 2;  // e:cmd(...)
  std::vector<Value> args;
  for (int i = first; i <= lua_gettop(L); ++i)
    args.push_back(to_value(L, i, (entity + ":" + command + " argument " + std::to_string(i - first + 1)).c_str()));
  Graph& g = graph_of(L);
  std::optional<Value> result;
  graph_job(g, [&] { result = g.entity(entity).call(command, args); });
  if (!result) return 0;
  push_value(L, *result);
  return 1;
}

// e.signals: its signals by name, as proxies; prints as "in u (vector), out y (vector)".
int l_signal_table_tostring(lua_State* L) {
  if (lua_type(L, 1) != LUA_TTABLE) throw Error("a signal table's __tostring was called on a " + std::string(lua_type_word(L, 1)));
  std::vector<std::string> paths;
  lua_pushnil(L);
  while (lua_next(L, 1) != 0) {
    if (SignalRef* ref = as_signal(L, -1)) paths.push_back(std::string(ref->entity) + "." + ref->signal);
    lua_pop(L, 1);
  }
  Graph& g = graph_of(L);
  std::string listing;
  graph_job(g, [&] {
    // in declaration order, which the table (a hash) does not keep
    if (paths.empty()) return;
    const Entity& e = g.entity(paths.front().substr(0, paths.front().find('.')));
    for (const auto& sig : e.signals())
      if (std::find(paths.begin(), paths.end(), sig->path()) != paths.end())
        listing += (listing.empty() ? "" : ", ") + std::string(sig->is_input() ? "in " : "out ") + sig->name() + " (" +
                   sig->describe_type() + ")";
  });
  lua_pushstring(L, listing.c_str());
  return 1;
}

void push_signal_table(lua_State* L, Graph& g, const std::string& entity) {
  std::vector<const SignalBase*> signals;
  graph_job(g, [&] {
    for (const auto& sig : g.entity(entity).signals()) signals.push_back(sig.get());
  });
  lua_createtable(L, 0, static_cast<int>(signals.size()));
  for (const SignalBase* sig : signals) {
    push_signal(L, *sig);
    lua_setfield(L, -2, sig->name().c_str());
  }
  if (luaL_newmetatable(L, "sotvsa.signals")) {
    lua_pushcfunction(L, guarded<l_signal_table_tostring>);
    lua_setfield(L, -2, "__tostring");
  }
  lua_setmetatable(L, -2);
}

int l_entity_index(lua_State* L) {
  const std::string entity = self_entity(L).entity;
  const std::string key = arg_string(L, 2, "entity field", "name");
  Graph& g = graph_of(L);
  enum class Kind { Signal, Parameter, Command, Name, Class, Signals, None } kind = Kind::None;
  Value param;
  const SignalBase* signal = nullptr;
  std::string text;
  graph_job(g, [&] {
    Entity& e = g.entity(entity);
    if ((signal = e.find_signal(key))) kind = Kind::Signal;
    else if (e.find_parameter(key)) {
      kind = Kind::Parameter;
      param = e.get_parameter(key);
    } else if (e.find_command(key)) kind = Kind::Command;
    else if (key == "name") kind = Kind::Name;
    else if (key == "signals") kind = Kind::Signals;
    else if (key == "class") {
      kind = Kind::Class;
      text = e.class_name();
    } else {
      std::string all;
      for (const auto& s : e.signals()) all += " " + s->name();
      for (const auto& p : e.parameters()) all += " " + p.name;
      for (const auto& c : e.commands()) all += " " + c.name;
      throw Error(e.class_name() + " '" + entity + "' has no signal, parameter or command '" + key + "'", entity,
                  "it has:" + all);
    }
  });
  switch (kind) {
    case Kind::Signal: push_signal(L, *signal); break;
    case Kind::Parameter: push_value(L, param); break;
    case Kind::Command:
      lua_pushstring(L, entity.c_str());
      lua_pushstring(L, key.c_str());
      lua_pushcclosure(L, guarded<l_command_call>, 2);
      break;
    case Kind::Name: lua_pushstring(L, entity.c_str()); break;
    case Kind::Class: lua_pushstring(L, text.c_str()); break;
    case Kind::Signals: push_signal_table(L, g, entity); break;
    case Kind::None: lua_pushnil(L); break;
  }
  return 1;
}

// e.param = v sets a parameter; e.input = v sets an input's constant.
int l_entity_newindex(lua_State* L) {
  const std::string entity = self_entity(L).entity;
  const std::string key = arg_string(L, 2, "entity field", "name");
  if (SignalRef* s = as_signal(L, 3)) {  // e.input = other.output: a plug
    const std::string from = std::string(s->entity) + "." + s->signal;
    Graph& g = graph_of(L);
    graph_job(g, [&] { g.plug(g.signal(from), g.entity(entity).signal(key)); });
    return 0;
  }
  const Value v = to_value(L, 3, (entity + "." + key).c_str());
  Graph& g = graph_of(L);
  graph_job(g, [&] {
    Entity& e = g.entity(entity);
    if (e.find_parameter(key)) e.set_parameter(key, v);
    else if (SignalBase* sig = e.find_signal(key)) g.set_constant(*sig, v);
    else e.set_parameter(key, v);  // throws, listing the parameters
  });
  return 0;
}

int l_entity_tostring(lua_State* L) {
  const std::string entity = self_entity(L).entity;
  Graph& g = graph_of(L);
  std::string text;
  graph_job(g, [&] {
    Entity* e = g.find(entity);
    text = e ? e->class_name() + " '" + entity + "'" : "deleted entity '" + entity + "'";
  });
  lua_pushstring(L, text.c_str());
  return 1;
}

int l_entity_eq(lua_State* L) {
  EntityRef* a = as_entity(L, 1);
  EntityRef* b = as_entity(L, 2);
  lua_pushboolean(L, a && b && std::strcmp(a->entity, b->entity) == 0);
  return 1;
}

// ---- signal proxy -------------------------------------------------------------------------

// s(t): the value at tick t (default: now)
int l_signal_call(lua_State* L) {
  auto* ref = &self_signal(L);
  const std::string entity = ref->entity, name = ref->signal;
  Graph& g = graph_of(L);
  const bool has_tick = !lua_isnoneornil(L, 2);
  const Tick requested = tick_arg(L, 2, 0, (entity + "." + name).c_str());
  Value v;
  graph_job(g, [&] { v = g.entity(entity).signal(name).value_at(has_tick ? requested : g.now()); });
  push_value(L, v);
  return 1;
}

int l_signal_index(lua_State* L) {
  auto* ref = &self_signal(L);
  const std::string entity = ref->entity, name = ref->signal;
  const std::string key = arg_string(L, 2, "signal field", "name");
  Graph& g = graph_of(L);
  std::string text;
  Value v;
  bool is_value = false, is_bool = false, flag = false, is_tick = false;
  Tick tick = 0;
  graph_job(g, [&] {
    SignalBase& s = g.entity(entity).signal(name);
    if (key == "value") {
      v = s.value_at(g.now());
      is_value = true;
    } else if (key == "type") text = s.describe_type();
    else if (key == "path") text = s.path();
    else if (key == "doc") text = s.doc();
    else if (key == "is_input") {
      is_bool = true;
      flag = s.is_input();
    } else if (key == "tick") {  // when its value was last computed (an input: its source's)
      const OutputBase* out = s.is_input() ? static_cast<InputBase&>(s).source() : &static_cast<OutputBase&>(s);
      is_tick = out && out->ever_computed();
      if (is_tick) tick = out->computed_tick();
    } else if (key == "source") {
      if (s.is_input() && static_cast<InputBase&>(s).source()) text = static_cast<InputBase&>(s).source()->path();
    } else
      throw Error("a signal has the fields value, type, path, doc, is_input, source and tick, not '" + key + "'",
                  s.path(), "call it to read its value at a tick: " + s.path() + "(t)");
  });
  if (is_value) push_value(L, v);
  else if (is_bool) lua_pushboolean(L, flag);
  else if (key == "tick") is_tick ? lua_pushinteger(L, tick) : lua_pushnil(L);
  else if (key == "source" && text.empty()) lua_pushnil(L);
  else lua_pushstring(L, text.c_str());
  return 1;
}

int l_signal_tostring(lua_State* L) {
  auto* ref = &self_signal(L);
  const std::string entity = ref->entity, name = ref->signal;
  Graph& g = graph_of(L);
  std::string text;
  graph_job(g, [&] {
    SignalBase& s = g.entity(entity).signal(name);
    text = std::string(s.is_input() ? "input " : "output ") + s.path() + " (" + s.describe_type() + ")";
  });
  lua_pushstring(L, text.c_str());
  return 1;
}

int l_quit(lua_State* L) {
  lua_pushboolean(L, 1);
  lua_setfield(L, LUA_REGISTRYINDEX, "sotvsa.quit");
  return 0;
}

const luaL_Reg kApi[] = {
    {"load_plugin", guarded<l_load_plugin>}, {"plugins", guarded<l_plugins>},
    {"classes", guarded<l_classes>},         {"new", guarded<l_new>},
    {"get", guarded<l_get>},                 {"delete", guarded<l_delete>},
    {"entities", guarded<l_entities>},       {"plug", guarded<l_plug>},
    {"unplug", guarded<l_unplug>},           {"set", guarded<l_set>},
    {"sink", guarded<l_sink>},               {"unsink", guarded<l_unsink>},
    {"sinks", guarded<l_sinks>},             {"records", guarded<l_records>},
    {"save", guarded<l_save>},
    {"period", guarded<l_period>},
    {"group", guarded<l_group>},             {"groups", guarded<l_groups>},
    {"assign", guarded<l_assign>},           {"boundary", guarded<l_boundary>},
    {"run", guarded<l_run>},                 {"start", guarded<l_start>},
    {"stop", guarded<l_stop>},               {"wait", guarded<l_wait>},
    {"running", guarded<l_running>},         {"now", guarded<l_now>},
    {"time", guarded<l_time>},               {"dt", guarded<l_dt>},
    {"trace", guarded<l_trace>},             {"dot", guarded<l_dot>},
    {"profile", guarded<l_profile>},         {"help", guarded<l_help>},
    {"quit", guarded<l_quit>},               {nullptr, nullptr}};

}  // namespace

void open_api(lua_State* L, Graph& graph) {
  lua_pushlightuserdata(L, &graph);
  lua_setfield(L, LUA_REGISTRYINDEX, "sotvsa.graph");

  luaL_newmetatable(L, kEntityMeta);
  const luaL_Reg entity_meta[] = {{"__index", guarded<l_entity_index>},
                                  {"__newindex", guarded<l_entity_newindex>},
                                  {"__tostring", guarded<l_entity_tostring>},
                                  {"__eq", guarded<l_entity_eq>},
                                  {nullptr, nullptr}};
  luaL_setfuncs(L, entity_meta, 0);
  lua_pop(L, 1);

  luaL_newmetatable(L, kSignalMeta);
  const luaL_Reg signal_meta[] = {{"__call", guarded<l_signal_call>},
                                  {"__index", guarded<l_signal_index>},
                                  {"__tostring", guarded<l_signal_tostring>},
                                  {nullptr, nullptr}};
  luaL_setfuncs(L, signal_meta, 0);
  lua_pop(L, 1);

  lua_pushglobaltable(L);
  luaL_setfuncs(L, kApi, 0);
  lua_pop(L, 1);

  // E.knee: the entity named knee
  lua_newtable(L);
  lua_newtable(L);
  lua_pushcfunction(L, guarded<l_entities_index>);
  lua_setfield(L, -2, "__index");
  lua_setmetatable(L, -2);
  lua_setglobal(L, "E");
}

}  // namespace sotvsa::lua
