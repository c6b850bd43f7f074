// Rate groups: their registry, the wiring rule across groups, and how the base tick
// applies and dispatches the other groups' ticks (inline or on their threads).
#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/tracer.hpp"
#include "named.hpp"
#include "thread_placement.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>

namespace sotvsa {

// ---- groups and boundaries --------------------------------------------------------------

namespace {
const std::string& group_name(const std::unique_ptr<RateGroup>& g) { return g->name(); }
}  // namespace

RateGroup::RateGroup(std::string name, const GroupOptions& options, int index)
    : name_(std::move(name)), options_(options), index_(index), serial_counter_(static_cast<std::uint64_t>(index)) {}

RateGroup::~RateGroup() {
  while (posted_first_) withdraw(*posted_first_);
  if (thread_.joinable()) {  // parked (no run is going: the graph is being destroyed)
    state_.store(kQuit, std::memory_order_release);
    state_.notify_all();
    thread_.join();
  }
}

void RateGroup::withdraw(PostedWork& work) {
  PostedWork* before = nullptr;
  for (PostedWork* w = posted_first_; w; before = w, w = w->next_) {
    if (w != &work) continue;
    (before ? before->next_ : posted_first_) = w->next_;
    if (posted_last_ == w) posted_last_ = before;
    break;
  }
  work.next_ = nullptr;
  work.group_ = nullptr;
}

PostedWork::~PostedWork() {
  if (group_) group_->withdraw(*this);
}

BoundaryBase::BoundaryBase(Graph& graph, std::string name, std::string doc)
    : Entity(graph, std::move(name), "Boundary", std::move(doc)) {}

namespace detail {
void throw_boundary_priming_loop(const BoundaryBase& b) {
  throw Error("boundary " + b.name() + " needs its own value to start: its writer's value depends on what it carries",
              b.name(), "give the loop a unit delay (a stateful entity) on one side");
}
void throw_boundary_safe_type(const BoundaryBase& b, const Value& v) {
  throw Error("boundary " + b.name() + " carries " + a_type(b.output().type()) + ", its safe value cannot be " +
                  a_type(type_of(v)),
              b.name() + ":set_safe", "give a value of the carried type");
}
}  // namespace detail

RateGroup& Graph::add_group(const std::string& name, const GroupOptions& options) {
  if (running()) throw Error("cannot add a rate group while the graph runs", "graph", "stop() first");
  if (find_group(name)) throw Error("a rate group named '" + name + "' already exists", "graph", "choose another name");
  if (name.empty()) throw Error("a rate group needs a name", "graph");
  if (groups_.size() >= kSerialStride)
    throw Error("too many rate groups (" + std::to_string(groups_.size()) + ")", "graph", "a graph has at most 63");
  if (options.period < 1)
    throw Error("rate group '" + name + "': the period must be at least 1 tick, got " + std::to_string(options.period),
                "graph", "the period is in base ticks, e.g. 10 for 1 kHz at dt = 1e-4");
  GroupOptions o = options;
  if (o.latency == 0) o.latency = o.period;
  if (o.latency < 1 || o.latency > o.period)
    throw Error("rate group '" + name + "': the latency must be within [1, period = " + std::to_string(o.period) +
                    "] ticks, got " + std::to_string(o.latency),
                "graph", "a tick's result is used from tick + latency on, and before the group's next tick");
  if (o.max_overruns < 0)
    throw Error("rate group '" + name + "': max_overruns must be >= 0, got " + std::to_string(o.max_overruns), "graph",
                "0 never enters safe mode");
  groups_.push_back(std::make_unique<RateGroup>(name, o, static_cast<int>(groups_.size())));
  layout_changed();
  return *groups_.back();
}

RateGroup* Graph::find_group(const std::string& name) const {
  return detail::find_named(groups_, name, group_name);
}

RateGroup& Graph::group(const std::string& name) const {
  if (RateGroup* g = find_group(name)) return *g;
  throw Error("no rate group named '" + name + "'", "graph",
              "the groups are: " + detail::list_names(groups_, group_name) + "; add one with group()");
}

std::vector<RateGroup*> Graph::groups() const {
  std::vector<RateGroup*> out;
  for (const auto& g : groups_) out.push_back(g.get());
  return out;
}

void Graph::assign(Entity& entity, RateGroup& group) { move_to_group({&entity}, group, false); }

namespace {
template <class T>
BoundaryBase& make_boundary(Graph& g, const std::string& name) {
  return g.add<Boundary<T>>(name);
}
}  // namespace

BoundaryBase& Graph::add_boundary(SignalBase& from, SignalBase& to, const std::string& name) {
  if (!to.is_input())
    throw Error("a boundary goes from an output to an input, not into " + to.path(), to.path(),
                "boundary(writer_group_output, reader_group_input)");
  if (from.type() != to.type())
    throw Error("cannot join " + from.path() + " (" + from.describe_type() + ") to " + to.path() + " (" +
                    to.describe_type() + "): the types differ",
                to.path(), "a boundary carries one type");
  BoundaryBase& b = add_boundary(from, to.entity().group(), name);
  plug(b.output(), to);
  return b;
}

BoundaryBase& Graph::add_boundary(SignalBase& from, RateGroup& reader, const std::string& name) {
  if (from.is_input())
    throw Error("a boundary carries an output, not the input " + from.path(), from.path(),
                "boundary(writer_group_output, reader_group_input)");
  if (&from.entity().group() == &reader)
    throw Error("a boundary from " + from.path() + " into rate group '" + reader.name() + "' would stay inside it",
                from.path(), "assign the two entities to their groups first, or plug them directly");
  for (const auto& e : entities_)  // one per source and reading group
    if (auto* b = dynamic_cast<BoundaryBase*>(e.get()); b && b->input().source_ == &from && b->reading_group_ == &reader)
      return *b;
  std::string n = name;
  if (n.empty()) {
    n = from.entity().name() + "_" + from.name() + "_to_" + reader.name();
    for (int i = 2; find(n); ++i) n = from.entity().name() + "_" + from.name() + "_to_" + reader.name() + std::to_string(i);
  }
  BoundaryBase* b = nullptr;
  switch (from.type()) {
    case ValueType::Double: b = &make_boundary<double>(*this, n); break;
    case ValueType::Int: b = &make_boundary<std::int64_t>(*this, n); break;
    case ValueType::Bool: b = &make_boundary<bool>(*this, n); break;
    case ValueType::Vector: b = &make_boundary<Eigen::VectorXd>(*this, n); break;
    case ValueType::Matrix: b = &make_boundary<Eigen::MatrixXd>(*this, n); break;
    default:
      throw Error("a boundary cannot carry " + a_type(from.type()) + " (" + from.path() + ")", from.path(),
                  "boundaries carry numbers, vectors and matrices");
  }
  b->reading_group_ = &reader;
  // Its output is computed by the reading group's thread: that group's serials.
  b->output().serial_counter_ = &reader.serial_counter_;
  b->input().set_shape(from.shape());
  b->output().set_shape(from.shape());
  try {
    plug(from, b->input());
  } catch (...) {
    remove(b->name());
    throw;
  }
  return *b;
}

std::vector<BoundaryBase*> Graph::assign_with_boundaries(const std::vector<Entity*>& entities, RateGroup& group) {
  return move_to_group(entities, group, true);
}

// Move entities into a group. With `cut`, every plug that would then cross groups is
// replaced by a boundary (an input read through a boundary into another group than its
// entity's new one is re-routed from the boundary's source); without, such a plug is
// refused. Either way every plug is checked, and a refusal leaves the graph as it was.
std::vector<BoundaryBase*> Graph::move_to_group(const std::vector<Entity*>& entities, RateGroup& group, bool cut) {
  for (Entity* e : entities) {
    if (running())
      throw Error("cannot move " + e->name() + " to another group while the graph runs", e->name(), "stop() first");
    if (dynamic_cast<BoundaryBase*>(e))
      throw Error("boundary " + e->name() + " belongs to the groups it joins", e->name(),
                  "assign the entities on either side instead");
  }
  // Work posted for a group's next tick was meant for the entities it holds now: it
  // applies before they move (the groups are idle between runs).
  for (const auto& g : groups_) apply_posted(*g, now_);
  auto target = [&](const Entity& e) -> RateGroup* {
    for (const Entity* m : entities)
      if (m == &e) return &group;
    return e.group_;
  };
  std::vector<std::pair<OutputBase*, InputBase*>> crossing;  // (source, input) to cut
  std::vector<BoundaryBase*> rerouted;
  if (cut)
    for (const auto& e : entities_) {
      if (dynamic_cast<BoundaryBase*>(e.get())) continue;
      for (const auto& s : e->signals_) {
        if (!s->is_input()) continue;
        auto* in = static_cast<InputBase*>(s.get());
        if (!in->source_) continue;
        if (auto* b = dynamic_cast<BoundaryBase*>(&in->source_->entity())) {
          if (b->reading_group_ != target(*e) && b->input().source_) {
            crossing.emplace_back(b->input().source_, in);
            rerouted.push_back(b);
          }
          continue;
        }
        if (target(in->source_->entity()) != target(*e)) crossing.emplace_back(in->source_, in);
      }
    }
  for (auto& [from, in] : crossing) {
    in->source_ = nullptr;  // replugged below; no default restored in between
    in->state().has_constant = false;
  }
  std::vector<BoundaryBase*> made;
  std::vector<RateGroup*> old;
  for (Entity* e : entities) old.push_back(e->group_);
  auto move = [](Entity& e, RateGroup& to) {  // its group, and the counter its signals draw from
    e.group_ = &to;
    e.serial_counter_ = &to.serial_counter_;
    for (const auto& s : e.signals_)
      if (!s->is_input()) static_cast<OutputBase&>(*s).serial_counter_ = &to.serial_counter_;
  };
  try {
    for (Entity* e : entities) move(*e, group);
    check_group_wiring();  // what still crosses goes through boundaries already
    for (auto& [from, in] : crossing) {
      if (from->entity().group_ == in->entity().group_) {  // re-routed back into its group
        plug(*from, *in);
        continue;
      }
      BoundaryBase& b = add_boundary(*from, in->entity().group(), "");
      plug(b.output(), *in);
      if (std::find(made.begin(), made.end(), &b) == made.end()) made.push_back(&b);
    }
    // A boundary re-routed away from that nothing reads any more goes.
    for (BoundaryBase* b : rerouted) {
      bool read = false;
      for (const auto& e : entities_) {
        for (const auto& s : e->signals_)
          if (s->is_input() && static_cast<const InputBase&>(*s).source_ == &b->output()) read = true;
        if (const auto* t = dynamic_cast<const Tracer*>(e.get()))
          for (const SignalBase* r : t->recorded()) read = read || r == &b->output();
      }
      if (!read && find(b->name())) remove(b->name());
    }
  } catch (...) {  // back as it was: the old groups, the direct plugs
    for (std::size_t i = 0; i < entities.size(); ++i) move(*entities[i], *old[i]);
    for (auto& [from, in] : crossing) in->source_ = from;
    layout_changed();
    touch();
    throw;
  }
  // A check compares serials of one counter (signal.hpp): the moved entities' serials
  // (outputs and constants) are drawn anew from the group's counter in the order they
  // had, so that what was older stays older and the moved outputs do not compute again.
  // (Being newer than every serial already in the group, they make the group's outputs
  // that read them compute once.)
  std::vector<std::uint64_t*> serials;
  for (Entity* e : entities)
    for (const auto& s : e->signals_) {
      if (!s->is_input()) serials.push_back(&static_cast<OutputBase&>(*s).serial_);
      else serials.push_back(&static_cast<InputBase&>(*s).state().constant_serial);
    }
  std::sort(serials.begin(), serials.end(), [](const std::uint64_t* a, const std::uint64_t* b) { return *a < *b; });
  for (std::uint64_t* serial : serials) *serial = (group.serial_counter_ += kSerialStride);
  layout_changed();
  touch();
  return made;
}

// Every plug between two entities (neither a boundary's end) stays inside one group.
void Graph::check_group_wiring() const {
  for (const auto& e : entities_) {
    if (const auto* b = dynamic_cast<const BoundaryBase*>(e.get())) {
      if (b->fallback().source_) check_plug_groups(*b->fallback().source_, b->fallback());
      continue;
    }
    for (const auto& s : e->signals_)
      if (s->is_input()) {
        const auto& in = static_cast<const InputBase&>(*s);
        if (in.source_) check_plug_groups(*in.source_, in);
      }
  }
}

// ---- the wiring rule ----------------------------------------------------------------------

// The group whose thread reads this output: its entity's, or a boundary's reading group.
RateGroup& Graph::group_of_source(const OutputBase& out) const {
  if (auto* b = dynamic_cast<const BoundaryBase*>(&out.entity()); b && &out == &b->output()) return *b->reading_group_;
  return *out.entity().group_;
}

RateGroup& Graph::group_of(const SignalBase& s) const {
  return s.is_input() ? group_of_input(static_cast<const InputBase&>(s)) : group_of_source(static_cast<const OutputBase&>(s));
}

// The group whose thread reads this input: its entity's, or a boundary's writer.
RateGroup& Graph::group_of_input(const InputBase& in) const {
  if (auto* b = dynamic_cast<const BoundaryBase*>(&in.entity()); b) {
    if (&in == b->fallback_) return *b->reading_group_;
    if (in.source_) return *in.source_->entity().group_;
    return *groups_.front();
  }
  return *in.entity().group_;
}

// `from` -> `to` within one group, or into / out of a boundary between two groups.
void Graph::check_plug_groups(const OutputBase& from, const InputBase& to) const {
  if (const auto* b = dynamic_cast<const BoundaryBase*>(&to.entity()); b && &to != b->fallback_) {
    // Its writer side: any group but the one it reads into.
    if (from.entity().group_ == b->reading_group_)
      throw Error("boundary " + b->name() + " would join rate group '" + b->reading_group_->name() + "' to itself",
                  to.path(), "plug " + from.path() + " directly");
    return;
  }
  const RateGroup& reader = group_of_input(to);  // a boundary's fallback: its reading group
  if (const auto* b = dynamic_cast<const BoundaryBase*>(&from.entity())) {
    if (b->reading_group_ != &reader)
      throw Error("boundary " + b->name() + " carries " + (b->input().source_ ? b->input().source_->path() : "a value") +
                      " into rate group '" + b->reading_group_->name() + "', not into '" + reader.name() + "' (" +
                      to.path() + ")",
                  to.path(), "add a boundary into '" + reader.name() + "' for " + to.path());
    return;
  }
  const RateGroup& writer = *from.entity().group_;
  if (&writer == &reader) return;
  throw Error("cannot plug " + from.path() + " (rate group '" + writer.name() + "') into " + to.path() +
                  " (rate group '" + reader.name() + "'): a value crosses groups only through a boundary",
              to.path(), "boundary(" + from.path() + ", " + to.path() + ") holds it with the group's latency");
}

// Partition what a run ticks by group, check the wiring and the tracers, prime the
// boundaries. Between ticks, on the run's thread (the groups idle).
void Graph::prepare_groups() {
  for (auto& g : groups_) {
    g->sinks_.clear();
    g->stateful_.clear();
    g->incoming_.clear();
    g->outgoing_.clear();
    g->size_checks_epoch_ = 0;
  }
  for (SignalBase* s : sinks_) s->entity().group_->sinks_.push_back(s);
  for (Entity* e : stateful_) e->group_->stateful_.push_back(e);
  for (const auto& e : entities_) {
    if (auto* b = dynamic_cast<BoundaryBase*>(e.get())) {
      b->writer_ = b->reader_ = nullptr;
      if (!b->input().source_) continue;  // unplugged: carries nothing
      RateGroup& w = *b->input().source_->entity().group_;
      if (&w == b->reading_group_)
        throw Error("boundary " + b->name() + " joins rate group '" + w.name() + "' to itself", b->name(),
                    "plug its source directly, or assign the entities to their groups");
      b->writer_ = &w;
      b->reader_ = b->reading_group_;
      w.outgoing_.push_back(b);
      b->reader_->incoming_.push_back(b);
      continue;
    }
    if (auto* tracer = dynamic_cast<const Tracer*>(e.get()))
      for (const SignalBase* s : tracer->recorded()) {
        const RateGroup& g = group_of(*s);
        if (&g != e->group_)
          throw Error("tracer " + e->name() + " (rate group '" + e->group_->name() + "') records " + s->path() +
                          " of rate group '" + g.name() + "'",
                      e->name(), "record a boundary's output in the tracer's group, or a tracer per group");
      }
  }
  check_group_wiring();
  slow_groups_.clear();
  for (std::size_t i = 1; i < groups_.size(); ++i) slow_groups_.push_back(groups_[i].get());
  std::stable_sort(slow_groups_.begin(), slow_groups_.end(),
                   [](const RateGroup* a, const RateGroup* b) { return a->period() < b->period(); });
  layout_prepared_ = layout_serial_;
  // Prime: a boundary first holds its writer's value now (one thread: nothing runs yet).
  for (const auto& g : groups_)
    for (BoundaryBase* b : g->outgoing_)
      if (!b->primed_) b->prime(now_);  // not through its output: a loop back to it is named
}

// ---- ticking -------------------------------------------------------------------------------

bool Graph::groups_idle() const {
  for (const RateGroup* g : slow_groups_)
    if (g->state_.load(std::memory_order_acquire) != RateGroup::kIdle) return false;
  return true;
}

bool Graph::result_due(Tick t) const {
  for (const RateGroup* g : slow_groups_)
    if (g->state_.load(std::memory_order_acquire) != RateGroup::kIdle && g->job_tick_ + g->latency() == t) return true;
  return false;
}

// Step 1 of the base tick: the results due at t reach their boundaries.
void Graph::apply_due(Tick t) {
  for (RateGroup* gp : slow_groups_) {
    RateGroup& g = *gp;
    int s = g.state_.load(std::memory_order_acquire);
    if (s == RateGroup::kIdle || t < g.job_tick_ + g.latency()) continue;
    GroupStats* st = g.stats_;
    if (s == RateGroup::kRequested) {
      if (groups_wait_) {  // as fast as possible: the result is worth the wait
        if (st) ++st->waits;
        while ((s = g.state_.load(std::memory_order_acquire)) == RateGroup::kRequested)
          g.state_.wait(RateGroup::kRequested, std::memory_order_acquire);
      } else {  // paced: never stall the base group; hold, count, maybe go safe
        if (!g.job_late_) {
          g.job_late_ = true;
          if (st) {
            ++st->overruns;
            if (st->first_overrun_tick < 0) st->first_overrun_tick = t;
            st->last_overrun_tick = t;
          }
          if (run_stats_) run_stats_->reproducible = false;
          ++g.late_in_a_row_;
          if (g.options().max_overruns > 0 && g.late_in_a_row_ >= g.options().max_overruns && !g.safe_mode_) {
            g.safe_mode_ = true;
            if (st) ++st->safe_mode_entries;
            for (BoundaryBase* b : g.outgoing_)
              if (b->reader_->is_base() && b->has_safe()) b->receive(true);
          }
        }
        continue;
      }
    }
    // Done: its result, on time or late.
    if (g.job_error_) {
      std::exception_ptr e = g.job_error_;
      g.job_error_ = nullptr;
      g.state_.store(RateGroup::kIdle, std::memory_order_release);
      const std::string where = "rate group '" + g.name() + "', its tick " + std::to_string(g.job_tick_);
      try {
        std::rethrow_exception(e);
      } catch (const Error& err) {
        throw Error(err.what_part() + " (in " + where + ")", err.where_part(), err.hint_part());
      } catch (const std::exception& err) {
        throw Error(std::string(err.what()) + " (in " + where + ")", g.name(),
                    "an entity of the group threw while computing");
      }
    }
    if (st) {
      if (g.job_late_ && g.job_us_ > static_cast<double>(g.latency()) * dt_ * 1e6) ++st->compute_overruns;
      if (g.job_us_ > st->compute.max_us) st->worst_tick = g.job_tick_;
      st->compute.add(g.job_us_);
      if (g.wake_us_ >= 0.0) st->jitter.add(g.wake_us_);
      ++st->ticks;
    }
    if (!g.job_late_) {
      g.late_in_a_row_ = 0;
      g.safe_mode_ = false;
    }
    for (BoundaryBase* b : g.outgoing_) {
      b->relay();
      if (b->reader_->is_base()) b->receive(g.safe_mode_);
    }
    g.state_.store(RateGroup::kIdle, std::memory_order_release);
  }
}

bool Graph::post(RateGroup& group, PostedWork& work) {
  if (group.is_base())
    throw Error("work is posted to a slower rate group, not to the base group", group.name(),
                "apply it at once: the base group ticks on the thread that posts");
  if (work.group_ == &group) return false;
  if (work.group_) work.group_->withdraw(work);  // pending for another group: it moves
  work.group_ = &group;
  work.next_ = nullptr;
  (group.posted_last_ ? group.posted_last_->next_ : group.posted_first_) = &work;
  group.posted_last_ = &work;
  return true;
}

// The work posted for a group, in posting order, at its tick k (the group idle).
void Graph::apply_posted(RateGroup& g, Tick k) {
  while (PostedWork* w = g.posted_first_) {
    g.withdraw(*w);
    w->apply(k);
  }
}

// Step 3 of the base tick: the groups whose tick t is receive their inputs and compute.
void Graph::dispatch(Tick t) {
  for (RateGroup* gp : slow_groups_) {
    RateGroup& g = *gp;
    if (t % g.period() != 0) continue;
    if (g.state_.load(std::memory_order_acquire) != RateGroup::kIdle) {  // paced: still busy
      if (g.stats_) {
        ++g.stats_->skipped;
        if (g.stats_->first_overrun_tick < 0) g.stats_->first_overrun_tick = t;
        g.stats_->last_overrun_tick = t;
      }
      if (run_stats_) run_stats_->reproducible = false;
      continue;
    }
    for (BoundaryBase* b : g.incoming_) {
      if (b->writer_->is_base()) {
        b->capture(t);
        b->relay();
      }
      b->receive(false);
    }
    apply_posted(g, t);
    g.job_tick_ = t;
    g.job_late_ = false;
    if (groups_threaded_) {
      g.dispatched_ns_ = std::chrono::duration_cast<std::chrono::nanoseconds>(
                             std::chrono::steady_clock::now().time_since_epoch())
                             .count();
      g.state_.store(RateGroup::kRequested, std::memory_order_release);
      g.state_.notify_all();
    } else {
      run_group_tick(g);
      g.state_.store(RateGroup::kDone, std::memory_order_release);
    }
  }
}

// A group's tick k: its sinks, its outgoing boundaries' values, its state update. Errors
// are kept for the base thread, which raises them when the result is due.
void Graph::run_group_tick(RateGroup& g) noexcept {
  using Clock = std::chrono::steady_clock;
  const Tick k = g.job_tick_;
  const auto start = Clock::now();
  try {
    refresh_sinks(g, k);
    for (BoundaryBase* b : g.outgoing_) b->capture(k);
    update_state(g, k);
  } catch (...) {
    g.job_error_ = std::current_exception();
  }
  g.job_us_ = std::chrono::duration<double, std::micro>(Clock::now() - start).count();
}

void Graph::group_thread(RateGroup& g) noexcept {
  detail::prefault_stack();  // its ticks' stack, touched before the first
  for (;;) {
    const int s = g.state_.load(std::memory_order_acquire);
    if (s == RateGroup::kRequested) {
      const std::int64_t now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                      std::chrono::steady_clock::now().time_since_epoch())
                                      .count();
      g.wake_us_ = static_cast<double>(now_ns - g.dispatched_ns_) * 1e-3;
      run_group_tick(g);
      g.state_.store(RateGroup::kDone, std::memory_order_release);
      g.state_.notify_all();
      continue;
    }
    if (s == RateGroup::kQuit) return;
    g.state_.wait(s, std::memory_order_acquire);
  }
}


void Graph::start_group_threads(const RunOptions& options, RunStats& stats) {
  for (RateGroup* g : slow_groups_) g->wake_us_ = -1.0;
  stats.groups.clear();
  stats.groups.reserve(slow_groups_.size());
  using GT = RunOptions::GroupThreads;
  groups_threaded_ = !slow_groups_.empty() &&
                     (options.group_threads == GT::threads || (options.group_threads == GT::automatic && options.realtime));
  groups_wait_ = !options.realtime;
  for (RateGroup* g : slow_groups_) {
    GroupStats& s = stats.groups.emplace_back();
    s.name = g->name();
    s.period = g->period();
    s.latency = g->latency();
    s.threaded = groups_threaded_;
    g->stats_ = &s;
  }
  run_stats_ = &stats;
  if (!groups_threaded_) return;
  // A group's thread starts with the first run that needs it and waits, parked, between
  // runs (no thread to make, no fresh stack to fault in at each run).
  for (RateGroup* g : slow_groups_) {
    if (!g->thread_.joinable()) g->thread_ = std::thread([this, g] { group_thread(*g); });
    if (options.realtime)
      detail::place_thread(g->thread_.native_handle(), g->options().cpu, g->options().priority,
                           "rate group '" + g->name() + "'");
  }
}

// The run ends: every group finishes the tick it computes (its result stays to be
// applied when the next run reaches its due tick); its thread waits for the next run.
void Graph::stop_group_threads() noexcept {
  for (RateGroup* g : slow_groups_) {
    while (g->state_.load(std::memory_order_acquire) == RateGroup::kRequested)
      g->state_.wait(RateGroup::kRequested, std::memory_order_acquire);
    g->stats_ = nullptr;
  }
  groups_threaded_ = false;
  groups_wait_ = true;
  run_stats_ = nullptr;
}

}  // namespace sotvsa
