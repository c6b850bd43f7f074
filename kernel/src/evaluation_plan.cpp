// Evaluation plans: the outputs a read checks, listed once per epoch and walked as an array.
//
// The idea: within one graph epoch the wiring, the parameters and every signal's time
// sensitivity are fixed, so the outputs that OutputBase::refresh_slow visits from a read
// root, and their order, are fixed too. The first read of a root in an epoch goes through
// the recursion (which resolves the sources and learns the time sensitivities), then
// lists that order: the depth-first post-order of the dependencies, each step with its
// resolved dependencies and the step that reached it (its caller in the recursion). The
// next reads in the epoch walk the list: check each output's dependencies' serials and
// compute where one moved. No recursion and no chain of dependent loads (the addresses of
// the outputs come from the array). Software prefetching of the steps ahead was measured
// and did not pay (docs/kernel.md).
//
// Same semantics as the recursion, step by step:
//  - an output already checked at t, or that nothing time-sensitive reaches (and valid),
//    is not computed (the recursion would not visit it, or would stop there);
//  - an output is computed, at t, iff it is invalid, time-dependent at a new tick, or one
//    of its dependencies' serials moved; the order of computes is the recursion's;
//  - an exception invalidates the output it came from and the steps that reached it (the
//    recursion's stack), so they recompute at the next read;
//  - an output read again while it is being computed is an evaluation loop (the root is
//    marked for the whole walk; an output in between is found one step later, when the
//    loop reaches the output being computed);
//  - a compute that moves the epoch (a Sequencer's plug inside a tick) makes the rest of
//    the walk go through the recursion, which resolves the new wiring.
// A plan is used only where every output it lists has period 1: the zero-order hold of a
// rated output skips its dependencies for a period, which the recursion keeps doing.
// Building a plan allocates (once per epoch, within the capacity of the last one after).
#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"
#include "sotvsa/kernel/signal.hpp"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <vector>

namespace sotvsa {

struct EvaluationPlan {
  // What a walk reads per step, in sequence: the output and copies of its dependencies'
  // links (they only change with the epoch), not read from the output's cold part. Up to
  // kInlineLinks in the step (the count is on the output's line that the step's check
  // reads first), beyond that in `spilled` (the first word points there).
  using SerialLink = OutputBase::SerialLink;
  static constexpr std::uint32_t kInlineLinks = 2;
  struct Step {
    OutputBase* output;
    SerialLink link[kInlineLinks];
    const SerialLink* links(std::uint32_t n) const {
      return n <= kInlineLinks ? link : reinterpret_cast<const SerialLink*>(link[0]);
    }
  };
  static_assert(sizeof(Step) == 24);
  std::uint64_t epoch = 0;  // built for this epoch (0: never)
  bool usable = false;      // false: the recursion evaluates the root in this epoch
  std::vector<Step> steps;  // dependencies first, the root last
  std::vector<SerialLink> spilled;  // the links of steps with more than kInlineLinks
  // Every step's serial counter: the root's group's (a plan listing another is not used).
  std::uint64_t* serial_counter = nullptr;
  // Per step, the step that reached it first (the recursion's caller); -1: the root. Read
  // only when an exception unwinds, so apart from the steps.
  std::vector<std::int32_t> parent;
  // The steps before the root in runs, one per dependency of the root first reached there:
  // the run ends with that dependency's step. A read after another root's in the same
  // tick finds that dependency checked and jumps over its run, which its check covered
  // (two sinks sharing a graph).
  std::vector<std::uint32_t> run_ends;
  std::vector<OutputBase*> parents;  // while building: each step's parent output

  // The walk (OutputBase::run_plan).
  struct Walk {
    const std::atomic<std::uint64_t>* epoch;  // the graph's
    const bool* profiling;                    // the graph's profiling switch
    std::uint64_t* serial_counter;            // the plan's
  };
  enum class StepResult { checked, loop, rewired };  // rewired: a compute moved the epoch
  template <bool kRoot>
  static StepResult check_step(const Step& s, Tick t, std::uint64_t epoch, const Walk& w);
};

void OutputBase::PlanDeleter::operator()(EvaluationPlan* plan) const { delete plan; }

namespace {
// Marks of the plan being built (a visited set without allocating), unique across graphs
// and threads.
std::atomic<std::uint64_t> plan_builds{0};
}  // namespace

// A read from outside a check (a sink, a compute reading an input, the shell).
void OutputBase::refresh_read(Tick t) {
  const std::uint64_t epoch = epoch_->load(std::memory_order_relaxed);
  if (checked_epoch_ == epoch && !evaluating_) {
    if (!time_sensitive_ && serial_valid_) {  // the unchanged tick: O(1)
      checked_tick_ = t;
      return;
    }
    if (plan_ && plan_->epoch == epoch && plan_->usable) {
      run_plan(t, epoch);
      return;
    }
  }
  refresh_slow(t, *epoch_);
  // The first check in this epoch: list its order for the next ones.
  if (checked_epoch_ == epoch && time_sensitive_ && !rated_ && (!plan_ || plan_->epoch != epoch) &&
      epoch_->load(std::memory_order_relaxed) == epoch)
    build_plan(epoch);
}

bool OutputBase::has_plan() const {
  return plan_ && plan_->usable && plan_->epoch == epoch_->load(std::memory_order_relaxed);
}

void OutputBase::build_plan(std::uint64_t epoch) {
  if (!plan_) plan_.reset(new EvaluationPlan);
  EvaluationPlan& p = *plan_;
  p.epoch = epoch;
  p.usable = false;
  p.steps.clear();
  p.parent.clear();
  p.run_ends.clear();
  p.parents.clear();
  p.spilled.clear();
  p.serial_counter = serial_counter_;
  if (!entity().graph().evaluation_plans()) return;
  const std::uint64_t mark = plan_builds.fetch_add(1, std::memory_order_relaxed) + 1;
  bool ok = true;
  // The recursion's visiting order: dependencies in order, each output once.
  auto visit = [&](auto& self, OutputBase& o, OutputBase* parent) -> void {
    o.plan_mark_ = mark;
    // Not checked in this epoch (its dependencies not resolved), rated, or drawing its
    // serials from another counter than the root's: not listable.
    if (o.checked_epoch_ != epoch || o.rated_ || o.serial_counter_ != p.serial_counter) {
      ok = false;
      return;
    }
    for (std::uint32_t i = 0; i < o.n_deps_ && ok; ++i)
      if (OutputBase* src = source_of(o.links()[i]); src && src->plan_mark_ != mark) self(self, *src, &o);
    o.plan_index_ = static_cast<std::uint32_t>(p.steps.size());
    EvaluationPlan::Step step{&o, {}};
    if (o.n_deps_ <= EvaluationPlan::kInlineLinks) {
      std::copy(o.links(), o.links() + o.n_deps_, step.link);
    } else {  // the offset for now (spilled may move while it grows), the address below
      step.link[0] = p.spilled.size();
      p.spilled.insert(p.spilled.end(), o.links(), o.links() + o.n_deps_);
    }
    p.steps.push_back(step);
    p.parent.push_back(-1);
    p.parents.push_back(parent);
    if (parent == this) p.run_ends.push_back(o.plan_index_);
  };
  visit(visit, *this, nullptr);
  if (!ok) return;
  for (std::size_t i = 0; i < p.steps.size(); ++i) {
    if (p.steps[i].output->n_deps_ > EvaluationPlan::kInlineLinks)
      p.steps[i].link[0] = reinterpret_cast<SerialLink>(p.spilled.data() + p.steps[i].link[0]);
    if (p.parents[i]) p.parent[i] = static_cast<std::int32_t>(p.parents[i]->plan_index_);
  }
  p.usable = true;
}

// Checks one output of the plan (its dependencies' serials, then a compute if one moved).
// kRoot: the root, marked as being evaluated for the whole walk.
template <bool kRoot>
inline EvaluationPlan::StepResult EvaluationPlan::check_step(const Step& s, Tick t, std::uint64_t epoch,
                                                             const Walk& w) {
  OutputBase& o = *s.output;
  if (o.checked_tick_ == t && o.checked_epoch_ == epoch) return StepResult::checked;
  if (!kRoot && o.evaluating_) [[unlikely]] return StepResult::loop;
  if (!o.time_sensitive_ && o.serial_valid_) {
    o.checked_tick_ = t;
    return StepResult::checked;
  }
  bool need = !o.serial_valid_ || o.compute_every_check_ || (o.time_dependent_ && o.computed_tick_ != t);
  // A dependency moved iff its serial is newer than this output's (signal.hpp).
  const std::uint64_t own = o.serial_;
  const std::uint32_t n = o.n_deps_;
  const SerialLink* const links = s.links(n);
  for (const SerialLink *l = links, *end = l + n; l != end; ++l) {
    if (OutputBase::serial_at(*l) > own) {
      if (o.shape_checks_) [[unlikely]] o.check_read_shape(static_cast<std::size_t>(l - links));
      need = true;
    }
  }
  if (need) {
    // compute_at without the parameter serial: within an epoch it is the one seen
    // (parameters move the epoch, and the epoch's first check recorded it).
    if (!kRoot) o.evaluating_ = true;
    if (*w.profiling) [[unlikely]] o.compute_profiled(t);
    else o.run_compute(t);
    if (!kRoot) o.evaluating_ = false;
    o.computed_tick_ = t;
    o.serial_ = (*w.serial_counter += kSerialStride);
    o.serial_valid_ = true;
    if (w.epoch->load(std::memory_order_relaxed) != epoch) [[unlikely]] {
      o.checked_tick_ = t;
      return StepResult::rewired;
    }
  }
  o.checked_tick_ = t;
  return StepResult::checked;
}

void OutputBase::run_plan(Tick t, std::uint64_t epoch) {
  using Step = EvaluationPlan::Step;
  using Result = EvaluationPlan::StepResult;
  Step* const steps = plan_->steps.data();
  Step* const root = steps + (plan_->steps.size() - 1);  // the root is the last step
  Step* s = steps;  // the step being checked: where an exception unwinds from
  // What the walk reads on every step, loaded once (the graph's: every step is of it).
  const EvaluationPlan::Walk w{epoch_, profiling_, plan_->serial_counter};
  evaluating_ = true;  // the root, for the whole walk (as in refresh_slow)
  try {
    bool same_epoch = true;
    for (const std::uint32_t run_end : plan_->run_ends) {
      Step* const last = steps + run_end;
      // Checked at t means its whole dependency closure was checked at t (or is valid and
      // time-insensitive, which a check only stamps): the steps of its run would all pass.
      if (last->output->checked_tick_ == t && last->output->checked_epoch_ == epoch) {
        s = last + 1;
        continue;
      }
      for (; s <= last; ++s) {
        const Result result = EvaluationPlan::check_step<false>(*s, t, epoch, w);
        if (result == Result::checked) [[likely]] continue;
        if (result == Result::loop) {
          // The output's own check, further up the stack, invalidates it: unwind from its
          // caller (it is not the root, so it has one).
          const OutputBase& looped = *s->output;
          s = steps + plan_->parent[static_cast<std::size_t>(s - steps)];
          looped.throw_evaluation_loop();
        }
        same_epoch = false;
        ++s;
        break;
      }
      if (!same_epoch) break;
    }
    if (same_epoch) {
      EvaluationPlan::check_step<true>(*root, t, epoch, w);
    } else {
      // A compute moved the epoch (a rewiring inside the tick): the rest by recursion,
      // which resolves the new wiring.
      for (; s <= root; ++s) {
        OutputBase& o = *s->output;
        if (&o == this) evaluating_ = false;  // refresh_slow marks it again
        if (o.checked_tick_ != t || o.checked_epoch_ != epoch) o.refresh_slow(t, *w.epoch);
      }
    }
  } catch (...) {
    // The recursion's stack at step s: the steps that reached it, up to the root.
    const std::int32_t* const parent = plan_->parent.data();
    for (std::int64_t k = s - steps; k >= 0; k = parent[k]) {
      steps[k].output->evaluating_ = false;
      steps[k].output->serial_valid_ = false;  // as the recursion: recompute next time
    }
    evaluating_ = false;
    throw;
  }
  evaluating_ = false;
}

}  // namespace sotvsa
