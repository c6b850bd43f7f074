// TorqueMetrics and TorqueMetricsBank: record a reference and an output (and, if plugged,
// the MPC's iterations, solve time and fault flag) at every tick, and report the paper's
// figures of merit through commands after the run (vsa/math/tracking_metrics).
// TorqueMetrics records one joint (scalar signals of size 1); TorqueMetricsBank records a
// robot's N joints from stacked vectors (VsaMpcBank's and VsaActuatorArray's layout), one
// entity instead of N TorqueMetrics and their 2N Selections, its queries taking the joint
// first. Both are thin adapters over one vsa::TrackingRecord (one channel, or N): the same
// statistics code, so joint j of a bank answers what a TorqueMetrics on joint j answers,
// bit for bit.
//
// Their memory does not grow with the run (vsa/math/tracking_record): whole-run figures
// (errors over the whole run, solver) come from running totals, window figures from the
// last `capacity` samples; a query that needs a forgotten sample is an error that says so.
// The ring is sized, and its pages faulted in, when capacity (or size) is set and at
// construction, so a tick allocates nothing and takes no page fault.
#include "vsa_entities.hpp"

#include "vsa/math/tracking_record.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace sotvsa::vsa {
namespace {

using Eigen::VectorXd;

// What both share: the record, its capacity and the commands. `per_joint`: each query on
// one joint's figures takes the joint (0-based) as its first argument.
class MetricsEntity : public Entity {
protected:
  MetricsEntity(Graph& g, std::string name, std::string class_name, std::string doc, bool per_joint)
      : Entity(g, std::move(name), std::move(class_name), std::move(doc)), per_joint_(per_joint) {
    set_stateful();
    add_parameter("capacity", capacity_,
                  "samples kept for the queries on part of a run (the last ones; sized before the run); "
                  "whole-run errors and solver figures cover every sample",
                  [](const std::int64_t& c) {
                    if (c < 1) throw Error("capacity must be >= 1", "capacity");
                  },
                  [this] { record_.set_window(static_cast<std::size_t>(capacity_)); });
    add_typed_command("clear", "forget what was recorded", [this] { record_.clear(); });
    add_typed_command("samples", "number of samples recorded", [this] { return record_.samples(); });
    add_typed_command("kept", "the samples kept for window queries: count, first and last time [s] (NaN: none)",
                      [this] {
                        VectorXd v(3);
                        v << static_cast<double>(record_.kept()), record_.oldest_kept_time(),
                            record_.kept() > 0 ? record_.last_time() : std::nan("");
                        return v;
                      });
    add_joint_command("steps",
                      "one row per reference step: time, from, to, rise time (-1: never), overshoot, settle error",
                      {{"threshold", "a jump of the reference larger than this is a step"}},
                      [this](std::size_t j, double threshold) {
                        const auto steps = answer("steps", [&] { return record_.steps(j, threshold); });
                        Eigen::MatrixXd m(static_cast<Eigen::Index>(steps.size()), 6);
                        for (std::size_t i = 0; i < steps.size(); ++i)
                          m.row(static_cast<Eigen::Index>(i)) << steps[i].time, steps[i].from, steps[i].to,
                              steps[i].rise_time, steps[i].overshoot, steps[i].settle_error;
                        return m;
                      });
    add_joint_command("errors", "RMS and peak |out - ref| over [t0, t1]", {{"t0", "from [s]"}, {"t1", "to [s]"}},
                      [this](std::size_t j, double t0, double t1) {
                        const auto e = answer("errors", [&] { return record_.errors(j, t0, t1); });
                        VectorXd v(2);
                        v << e.rms, e.peak;
                        return v;
                      });
    add_joint_command("recovery", "time after t_event until |out - ref| stays within band (-1: never)",
                      {{"t_event", "[s]"}, {"band", "[N m]"}}, [this](std::size_t j, double t_event, double band) {
                        return answer("recovery", [&] { return record_.recovery(j, t_event, band); });
                      });
    add_joint_command("solver", "mean and max iterations, mean and max solve time [us], faults", [this](std::size_t j) {
      const auto s = record_.solver(j);
      VectorXd v(5);
      v << s.mean_iterations, s.max_iterations, s.mean_solve_us, s.max_solve_us, s.faults;
      return v;
    });
  }

  void prepare() override { record_.set_window(static_cast<std::size_t>(capacity_)); }  // sized when set already

  TrackingRecord record_{static_cast<std::size_t>(kDefaultCapacity)};

private:
  static constexpr std::int64_t kDefaultCapacity = 200'000;  // 20 s at 10 kHz, 2.4 MB per joint

  // A command on one joint's figures, fn(joint, arguments...), typed as add_typed_command's
  // (one ArgumentDoc per argument after the joint): with per_joint_ the joint (0-based) is
  // the command's first argument, else it is 0.
  template <std::size_t N, class Fn>
  void add_joint_command(const std::string& name, std::string doc, const ArgumentDoc (&args)[N], Fn fn) {
    bind_joint_command<N>(name, std::move(doc), args, std::move(fn), &Fn::operator());
  }
  template <class Fn>
  void add_joint_command(const std::string& name, std::string doc, Fn fn) {  // no argument but the joint
    bind_joint_command<0>(name, std::move(doc), nullptr, std::move(fn), &Fn::operator());
  }
  // The arguments' types A... are those of fn's operator() after the joint.
  template <std::size_t N, class Fn, class R, class... A>
  void bind_joint_command(const std::string& name, std::string doc, const ArgumentDoc* args, Fn fn,
                          R (Fn::*)(std::size_t, A...) const) {
    static_assert(sizeof...(A) == N, "add_joint_command: give one ArgumentDoc per argument after the joint");
    if (!per_joint_) {
      if constexpr (N == 0) {
        add_typed_command(name, std::move(doc), [fn] { return fn(0); });
      } else {
        ArgumentDoc docs[N];
        std::copy(args, args + N, docs);
        add_typed_command(name, std::move(doc), docs, [fn](A... a) { return fn(0, a...); });
      }
      return;
    }
    ArgumentDoc docs[N + 1] = {{"joint", "the joint (0-based, the stacked signals' order)"}};
    std::copy(args, args + N, docs + 1);
    add_typed_command(name, std::move(doc) + ", of one joint", docs,
                      [this, name, fn](std::int64_t j, A... a) { return fn(joint(j, name), a...); });
  }
  std::size_t joint(std::int64_t j, const std::string& command) const {
    if (j < 0 || static_cast<std::size_t>(j) >= record_.channels())
      throw Error("no joint " + std::to_string(j), name() + ":" + command,
                  "give an index in [0, " + std::to_string(record_.channels() - 1) + "]");
    return static_cast<std::size_t>(j);
  }

  // A query the record cannot answer exactly becomes an error that says what to change.
  template <class Query>
  auto answer(const char* command, Query&& query) const -> decltype(query()) {
    try {
      return query();
    } catch (const OutsideRecordWindow& e) {
      throw Error(e.what(), name() + ":" + command,
                  "set " + name() + ".capacity (samples kept) to cover the window before the run "
                  "(hrp2.joint_stage: options.metrics_window [s])");
    }
  }

  bool per_joint_;
  std::int64_t capacity_ = kDefaultCapacity;
};

class TorqueMetrics final : public MetricsEntity {
public:
  TorqueMetrics(Graph& g, std::string name)
      : MetricsEntity(g, std::move(name), "TorqueMetrics",
                      "records ref and out each tick; reports rise time, overshoot, errors, recovery, solver load",
                      false) {
    for (auto* in : {&ref_in_, &out_in_, &iterations_, &solve_us_}) in->set_shape({1, 1});
    iterations_.set_default(VectorXd::Zero(1));
    solve_us_.set_default(VectorXd::Zero(1));
    fault_.set_default(false);
  }

  void sample(Tick t) override {
    record_.add(static_cast<double>(t) * graph().dt(), ref_in_(t)[0], out_in_(t)[0],
                static_cast<int>(iterations_(t)[0]), solve_us_(t)[0], fault_(t));
  }

private:
  Input<VectorXd>& ref_in_ = add_input<VectorXd>("ref", "reference [N m]");
  Input<VectorXd>& out_in_ = add_input<VectorXd>("out", "measured output [N m]");
  Input<VectorXd>& iterations_ = add_input<VectorXd>("iterations", "solver iterations (optional)");
  Input<VectorXd>& solve_us_ = add_input<VectorXd>("solve_us", "solve time [us] (optional)");
  Input<bool>& fault_ = add_input<bool>("fault", "solver fault flag (optional)");
};

class TorqueMetricsBank final : public MetricsEntity {
public:
  TorqueMetricsBank(Graph& g, std::string name)
      : MetricsEntity(g, std::move(name), "TorqueMetricsBank",
                      "TorqueMetrics of N joints from stacked signals (ref, out, iterations, faults: N each); "
                      "the queries take the joint first",
                      true) {
    // The ring is sized for N joints when size is set: set capacity first when it is
    // smaller than the default (20 s: 98 MB for 30 joints).
    add_parameter("size", size_,
                  "the number of joints N (sizes the inputs and the record, for capacity samples: set capacity "
                  "first; a new size forgets the record)",
                  [](const std::int64_t& n) {
                    if (n < 1) throw Error("size must be >= 1", "size");
                  },
                  [this] { resize(); });
    solve_us_.set_shape({1, 1});
    solve_us_.set_default(VectorXd::Zero(1));
    resize();
  }

  void sample(Tick t) override {
    const VectorXd& ref = ref_in_(t);
    const VectorXd& out = out_in_(t);
    const VectorXd& iterations = iterations_(t);
    const VectorXd& faults = faults_(t);
    record_.add(static_cast<double>(t) * graph().dt(), ref.data(), out.data(), iterations.data(), solve_us_(t)[0],
                faults.data());
  }

private:
  void resize() {
    const auto n = static_cast<Eigen::Index>(size_);
    for (auto* in : {&ref_in_, &out_in_, &iterations_, &faults_}) in->set_shape({n, 1});
    iterations_.set_default(VectorXd::Zero(n));
    faults_.set_default(VectorXd::Zero(n));
    record_.set_channels(static_cast<std::size_t>(size_));
  }

  std::int64_t size_ = 1;
  Input<VectorXd>& ref_in_ = add_input<VectorXd>("ref", "references (N) [N m], e.g. the torque references");
  Input<VectorXd>& out_in_ = add_input<VectorXd>("out", "measured outputs (N) [N m], e.g. VsaActuatorArray.tau");
  Input<VectorXd>& iterations_ = add_input<VectorXd>("iterations", "solver iterations (N), e.g. VsaMpcBank.iterations "
                                                     "(optional)");
  Input<VectorXd>& solve_us_ = add_input<VectorXd>("solve_us", "solve time [us] (1), e.g. VsaMpcBank.solve_us "
                                                   "(optional)");
  Input<VectorXd>& faults_ = add_input<VectorXd>("faults", "non-zero where the joint's solver faulted (N), e.g. "
                                                 "VsaMpcBank.faults (optional)");
};

}  // namespace

void register_metrics(EntityFactory& factory) {
  factory.add<TorqueMetrics>("TorqueMetrics", "torque-tracking figures of merit of a run");
  factory.add<TorqueMetricsBank>("TorqueMetricsBank", "torque-tracking figures of merit of a robot's joints (stacked)");
}

}  // namespace sotvsa::vsa
