// Graph structure: entities, names and wiring checks (types, sizes, cycles).
#include "sotvsa/kernel/graph.hpp"

#include "sotvsa/kernel/factory.hpp"

#include "input_slab.hpp"

#include <algorithm>
#include <chrono>
#include <cctype>
#include <cmath>
#include <functional>
#include <set>

namespace sotvsa {

namespace {
std::string entity_names(const std::vector<std::unique_ptr<Entity>>& entities) {
  std::string s;
  for (const auto& e : entities) s += (s.empty() ? "" : ", ") + e->name();
  return s.empty() ? "(none yet)" : s;
}
}  // namespace

thread_local std::int64_t Graph::profile_child_ns_ = 0;

Graph::Graph(double dt) : input_slab_(std::make_unique<InputSlab>()) {
  groups_.push_back(std::make_unique<RateGroup>("base", GroupOptions{}, 0));
  set_dt(dt);
}

Graph::~Graph() {
  stop();
  // Entities may hold pointers into each other (tracers, plugs): drop the wiring first.
  for (auto& e : entities_)
    for (auto& s : e->signals_)
      if (s->is_input()) static_cast<InputBase*>(s.get())->source_ = nullptr;
  while (!entities_.empty()) entities_.pop_back();
}

void Graph::set_dt(double dt) {
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw Error("dt must be a positive number of seconds, got " + std::to_string(dt), "graph",
                "e.g. 1e-4 for a 10 kHz base rate");
  if (running()) throw Error("cannot change dt while the graph runs", "graph", "stop() first");
  dt_ = dt;
  // Any compute may read dt (a generator's time t * dt, an integrator's step): values
  // cached for the old dt are wrong even at the same tick, so forget them all.
  for (auto& e : entities_)
    for (auto& s : e->signals_)
      if (!s->is_input()) static_cast<OutputBase*>(s.get())->invalidate();
  touch();
}

Tick Graph::ticks_for(double seconds) const { return static_cast<Tick>(std::llround(seconds / dt_)); }

// ---- entities -----------------------------------------------------------------------------

void Graph::check_new_entity_name(const std::string& name) const {
  if (name.empty()) throw Error("an entity name cannot be empty", "graph");
  if (std::isdigit(static_cast<unsigned char>(name[0])))
    throw Error("entity name '" + name + "' starts with a digit", "graph",
                "names are used as Lua identifiers and in signal paths 'entity.signal'");
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_'))
      throw Error("entity name '" + name + "' has a character other than letters, digits and _", "graph",
                  "names are used as Lua identifiers and in signal paths 'entity.signal'");
  if (by_name_.count(name))
    throw Error("an entity named '" + name + "' already exists (" + by_name_.at(name)->class_name() + ")", "graph",
                "choose another name, or delete('" + name + "') first");
}

Entity& Graph::create(const std::string& class_name, const std::string& name) {
  check_new_entity_name(name);
  const EntityClass& c = EntityFactory::instance().get(class_name);
  auto e = c.make(*this, name);
  Entity& ref = *e;
  adopt(std::move(e));
  return ref;
}

void Graph::adopt(std::unique_ptr<Entity> entity) {
  entity->group_ = groups_.front().get();
  by_name_[entity->name()] = entity.get();
  if (entity->stateful()) stateful_.push_back(entity.get());
  entities_.push_back(std::move(entity));
  layout_changed();
  touch();
}

// An input losing its source (unplug, or its source's entity deleted): back to its
// entity's default value if it has one, else unset.
void Graph::disconnect(InputBase& in) {
  in.source_ = nullptr;
  in.state().has_constant = false;
  if (in.state().has_default) in.restore_default();
}

void Graph::remove(const std::string& name) {
  Entity& victim = entity(name);
  for (auto& e : entities_) {
    if (e.get() == &victim) continue;
    for (auto& s : e->signals_) {
      if (s->is_input()) {
        auto* in = static_cast<InputBase*>(s.get());
        if (in->source_ && &in->source_->entity() == &victim) disconnect(*in);
      }
    }
    for (auto& s : victim.signals_) e->forget_signal(*s);
  }
  sinks_.erase(std::remove_if(sinks_.begin(), sinks_.end(), [&](SignalBase* s) { return &s->entity() == &victim; }),
               sinks_.end());
  stateful_.erase(std::remove(stateful_.begin(), stateful_.end(), &victim), stateful_.end());
  by_name_.erase(name);
  entities_.erase(std::find_if(entities_.begin(), entities_.end(), [&](auto& e) { return e.get() == &victim; }));
  layout_changed();
  touch();
}

Entity* Graph::find(const std::string& name) const {
  auto it = by_name_.find(name);
  return it == by_name_.end() ? nullptr : it->second;
}

Entity& Graph::entity(const std::string& name) const {
  if (Entity* e = find(name)) return *e;
  throw Error("no entity named '" + name + "'", "graph", "the entities are: " + entity_names(entities_));
}

std::vector<Entity*> Graph::entities() const {
  std::vector<Entity*> out;
  for (const auto& e : entities_) out.push_back(e.get());
  return out;
}

SignalBase& Graph::signal(const std::string& path) const {
  const auto dot = path.find('.');
  if (dot == std::string::npos)
    throw Error("'" + path + "' is not a signal path", "graph", "write it as entity.signal, e.g. knee.tau");
  return entity(path.substr(0, dot)).signal(path.substr(dot + 1));
}

// ---- wiring -------------------------------------------------------------------------------

void Graph::plug(SignalBase& from, SignalBase& to) {
  if (from.is_input())
    throw Error("cannot plug from " + from.path() + ": it is an input", from.path(),
                "plug(output, input) goes from an output to an input");
  if (!to.is_input())
    throw Error("cannot plug into " + to.path() + ": it is an output", to.path(),
                "plug(output, input) goes from an output to an input");
  // Signals of another graph would dangle when that graph goes, and do not share this
  // graph's clock, epoch or serials.
  if (&from.entity().graph() != this || &to.entity().graph() != this)
    throw Error("cannot plug " + from.path() + " into " + to.path() + ": they are not both in this graph", to.path(),
                "entities of two graphs cannot be wired together");
  if (from.type() != to.type())
    throw Error("cannot plug " + from.path() + " (" + from.describe_type() + ") into " + to.path() + " (" +
                    to.describe_type() + "): the types differ",
                to.path(), "insert a conversion entity, or plug an output of the same type");
  if (from.shape().known() && to.shape().known() && !(from.shape() == to.shape()))
    throw Error("cannot plug " + from.path() + " (" + from.describe_type() + ") into " + to.path() + " (" +
                    to.describe_type() + "): the sizes differ",
                to.path(), "select the right part with a Selection entity, or resize one of them");
  auto& out = static_cast<OutputBase&>(from);
  auto& in = static_cast<InputBase&>(to);
  check_no_cycle(out, in);
  check_plug_groups(out, in);
  in.source_ = &out;
  in.state().has_constant = false;
  layout_changed();
  touch();
}

// Plugging `from` into `to` closes a cycle iff `from` already depends on `to`.
void Graph::check_no_cycle(OutputBase& from, InputBase& to) const {
  std::set<const OutputBase*> visited;
  std::vector<const SignalBase*> trail;  // from `from` back to `to`
  std::function<bool(const OutputBase&)> reaches = [&](const OutputBase& o) -> bool {
    if (!visited.insert(&o).second) return false;
    trail.push_back(&o);
    for (const auto& d : o.deps_) {
      trail.push_back(d.input);
      if (d.input == &to) return true;
      if (d.input->source_ && reaches(*d.input->source_)) return true;
      trail.pop_back();
    }
    trail.pop_back();
    return false;
  };
  if (!reaches(from)) return;
  std::string cycle;
  for (auto it = trail.rbegin(); it != trail.rend(); ++it) cycle += (*it)->path() + " -> ";
  cycle += to.path();
  throw Error("plugging " + from.path() + " into " + to.path() + " would close a cycle: " + cycle, to.path(),
              "break the loop with a unit delay (a UnitDelay or Integrator entity, or a simulator's state output)");
}

void Graph::unplug(SignalBase& input) {
  if (!input.is_input()) throw Error("cannot unplug " + input.path() + ": it is an output", input.path());
  disconnect(static_cast<InputBase&>(input));
  layout_changed();
  touch();
}

void Graph::set_constant(SignalBase& input, const Value& value) {
  if (!input.is_input())
    throw Error("cannot set " + input.path() + ": it is an output, computed by its entity", input.path(),
                "set the inputs or parameters it is computed from");
  static_cast<InputBase&>(input).set_constant(value);
}

// ---- sinks --------------------------------------------------------------------------------

void Graph::add_sink(SignalBase& signal) {
  if (std::find(sinks_.begin(), sinks_.end(), &signal) == sinks_.end()) sinks_.push_back(&signal);
  layout_changed();
}

void Graph::remove_sink(SignalBase& signal) {
  sinks_.erase(std::remove(sinks_.begin(), sinks_.end(), &signal), sinks_.end());
  layout_changed();
}

void Graph::prepare() {
  // Every input that a run will read must be plugged or constant: walk from the sinks
  // and from the inputs of stateful entities (read in their sample phase).
  std::set<const OutputBase*> seen;
  std::function<void(const InputBase&, const std::string&)> check_input;
  std::function<void(const OutputBase&, const std::string&)> check_output = [&](const OutputBase& o,
                                                                                const std::string& why) {
    if (!seen.insert(&o).second) return;
    for (const auto& d : o.deps_) check_input(*d.input, why);
  };
  check_input = [&](const InputBase& in, const std::string& why) {
    if (!in.ready())
      throw Error("input " + in.path() + " (" + in.describe_type() + ") is neither plugged nor set to a constant",
                  in.path() + ", needed by " + why,
                  "plug an output into it or set a constant before running");
    if (in.source_) check_output(*in.source_, why);
  };
  for (SignalBase* s : sinks_) {
    if (s->is_input()) check_input(static_cast<InputBase&>(*s), "sink " + s->path());
    else check_output(static_cast<OutputBase&>(*s), "sink " + s->path());
  }
  for (Entity* e : stateful_)
    for (auto& s : e->signals_)
      if (s->is_input()) check_input(static_cast<InputBase&>(*s), e->name() + " (its state update)");
  for (auto& e : entities_) e->prepare();
  prepare_groups();
}

// A stateful entity's sample() reads inputs no output depends on, so refresh_slow does
// not check their sizes: the inputs plug() could not check are listed once per epoch
// (the list is rebuilt after a rewiring, within its capacity) and checked here. Per
// group, on the thread that ticks it.
void Graph::check_stateful_input_sizes(RateGroup& group, Tick t) {
  const std::uint64_t epoch = epoch_.load(std::memory_order_relaxed);
  if (group.size_checks_epoch_ != epoch) {
    group.size_checks_.clear();
    for (Entity* e : group.stateful_)
      for (auto& s : e->signals_)
        if (s->is_input() && static_cast<InputBase&>(*s).size_checked_at_run_time())
          group.size_checks_.push_back(static_cast<InputBase*>(s.get()));
    group.size_checks_epoch_ = epoch;
  }
  for (InputBase* in : group.size_checks_) {
    in->source_->refresh(t);
    in->check_read_shape(in->source_->value_shape());
  }
}

// A group's sinks at t, then the sizes of its stateful entities' inputs.
void Graph::refresh_sinks(RateGroup& group, Tick t) {
  for (SignalBase* s : group.sinks_) {
    if (s->is_input()) static_cast<InputBase*>(s)->refresh(t);
    else static_cast<OutputBase*>(s)->refresh(t);
  }
  check_stateful_input_sizes(group, t);
}

// A group's stateful entities: every sample(t), then every commit(t).
void Graph::update_state(RateGroup& group, Tick t) {
  if (profiling_) {
    for (Entity* e : group.stateful_) profile_state_call(*e, t, &Entity::sample);
    for (Entity* e : group.stateful_) profile_state_call(*e, t, &Entity::commit);
  } else {
    for (Entity* e : group.stateful_) e->sample(t);
    for (Entity* e : group.stateful_) e->commit(t);
  }
}

// The base group's tick t (rate_group.hpp has the order and why).
void Graph::tick_once() {
  const Tick t = now_;
  drain_us_ = 0.0;
  if (layout_prepared_ != layout_serial_) prepare_groups();
  if (!slow_groups_.empty()) apply_due(t);
  // Shell changes (a background run) apply here, while no group computes; their time is
  // not the tick's compute (run_loop takes drain_us_ out).
  if (pending_.load(std::memory_order_acquire) && groups_idle()) {
    const auto d0 = std::chrono::steady_clock::now();
    drain_between_ticks();
    if (layout_prepared_ != layout_serial_) prepare_groups();
    drain_us_ = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - d0).count();
  }
  if (tick_hooks_.before) tick_hooks_.before(tick_hooks_.context, t);
  try {
    RateGroup& base = *groups_.front();
    refresh_sinks(base, t);
    if (!slow_groups_.empty()) dispatch(t);
    update_state(base, t);
  } catch (...) {
    if (tick_hooks_.after) tick_hooks_.after(tick_hooks_.context, t);
    throw;
  }
  if (tick_hooks_.after) tick_hooks_.after(tick_hooks_.context, t);
  ++now_;
}

// sample() or commit() timed as an output's compute is (OutputBase::compute_profiled):
// exclusive time, what it made other entities compute charged to them.
void Graph::profile_state_call(Entity& e, Tick t, void (Entity::*call)(Tick)) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const std::int64_t saved_child = profile_child_ns_;
  profile_child_ns_ = 0;
  (e.*call)(t);
  const std::int64_t elapsed = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count();
  e.profile_ns_ += elapsed - profile_child_ns_;
  e.profile_state_calls_ += 1;
  profile_child_ns_ = saved_child + elapsed;
}

void Graph::step() { tick_once(); }

void Graph::set_tick_hooks(const TickHooks& hooks) {
  between_ticks([this, hooks] { tick_hooks_ = hooks; });
}

}  // namespace sotvsa
