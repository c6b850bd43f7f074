// TorqueMetrics: records a reference and an output (and, if plugged, the MPC's iterations,
// solve time and fault flag) at every tick, and reports the paper's figures of merit
// through commands after the run (vsa/math/tracking_metrics).
//
// Its memory does not grow with the run (vsa/math/tracking_record): whole-run figures
// (errors over the whole run, solver) come from running totals, window figures from the
// last `capacity` samples; a query that needs a forgotten sample is an error that says so.
// The ring is sized, and its pages faulted in, when capacity is set (and at construction),
// so a tick allocates nothing and takes no page fault.
#include "vsa_entities.hpp"

#include "vsa/math/tracking_record.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <cmath>

namespace sotvsa::vsa {
namespace {

using Eigen::VectorXd;

class TorqueMetrics final : public Entity {
public:
  TorqueMetrics(Graph& g, std::string name)
      : Entity(g, std::move(name), "TorqueMetrics",
               "records ref and out each tick; reports rise time, overshoot, errors, recovery, solver load") {
    set_stateful();
    add_parameter("capacity", capacity_,
                  "samples kept for the queries on part of a run (the last ones; sized before the run); "
                  "whole-run errors and solver figures cover every sample",
                  [](const std::int64_t& c) {
                    if (c < 1) throw Error("capacity must be >= 1", "TorqueMetrics.capacity");
                  },
                  [this] { record_.set_window(static_cast<std::size_t>(capacity_)); });
    for (auto* in : {&ref_in_, &out_in_, &iterations_, &solve_us_}) in->set_shape({1, 1});
    iterations_.set_default(VectorXd::Zero(1));
    solve_us_.set_default(VectorXd::Zero(1));
    fault_.set_default(false);
    add_command("clear", "forget what was recorded", {}, [this](const std::vector<Value>&) {
      record_.clear();
      return std::optional<Value>{};
    });
    add_command("samples", "number of samples recorded", {}, [this](const std::vector<Value>&) {
      return std::optional<Value>(record_.samples());
    });
    add_command("kept", "the samples kept for window queries: count, first and last time [s] (NaN: none)", {},
                [this](const std::vector<Value>&) -> std::optional<Value> {
                  VectorXd v(3);
                  v << static_cast<double>(record_.kept()), record_.oldest_kept_time(),
                      record_.kept() > 0 ? record_.last_time() : std::nan("");
                  return Value(v);
                });
    add_command("steps", "one row per reference step: time, from, to, rise time (-1: never), overshoot, settle error",
                {{"threshold", ValueType::Double, "a jump of the reference larger than this is a step"}},
                [this](const std::vector<Value>& a) -> std::optional<Value> {
                  const auto steps = answer("steps", [&] { return record_.steps(std::get<double>(a[0])); });
                  Eigen::MatrixXd m(static_cast<Eigen::Index>(steps.size()), 6);
                  for (std::size_t i = 0; i < steps.size(); ++i)
                    m.row(static_cast<Eigen::Index>(i)) << steps[i].time, steps[i].from, steps[i].to,
                        steps[i].rise_time, steps[i].overshoot, steps[i].settle_error;
                  return Value(m);
                });
    add_command("errors", "RMS and peak |out - ref| over [t0, t1]",
                {{"t0", ValueType::Double, "from [s]"}, {"t1", ValueType::Double, "to [s]"}},
                [this](const std::vector<Value>& a) -> std::optional<Value> {
                  const auto e = answer("errors",
                                        [&] { return record_.errors(std::get<double>(a[0]), std::get<double>(a[1])); });
                  Eigen::VectorXd v(2);
                  v << e.rms, e.peak;
                  return Value(v);
                });
    add_command("recovery", "time after t_event until |out - ref| stays within band (-1: never)",
                {{"t_event", ValueType::Double, "[s]"}, {"band", ValueType::Double, "[N m]"}},
                [this](const std::vector<Value>& a) -> std::optional<Value> {
                  return Value(answer(
                      "recovery", [&] { return record_.recovery(std::get<double>(a[0]), std::get<double>(a[1])); }));
                });
    add_command("solver", "mean and max iterations, mean and max solve time [us], faults", {},
                [this](const std::vector<Value>&) -> std::optional<Value> {
                  const auto s = record_.solver();
                  Eigen::VectorXd v(5);
                  v << s.mean_iterations, s.max_iterations, s.mean_solve_us, s.max_solve_us, s.faults;
                  return Value(v);
                });
  }

  void prepare() override { record_.set_window(static_cast<std::size_t>(capacity_)); }  // sized when set already
  void sample(Tick t) override {
    record_.add(static_cast<double>(t) * graph().dt(), ref_in_(t)[0], out_in_(t)[0],
                static_cast<int>(iterations_(t)[0]), solve_us_(t)[0], fault_(t));
  }

private:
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

  std::int64_t capacity_ = 200'000;  // 20 s at 10 kHz, 4.8 MB
  TrackingRecord record_{static_cast<std::size_t>(capacity_)};
  Input<VectorXd>& ref_in_ = add_input<VectorXd>("ref", "reference [N m]");
  Input<VectorXd>& out_in_ = add_input<VectorXd>("out", "measured output [N m]");
  Input<VectorXd>& iterations_ = add_input<VectorXd>("iterations", "solver iterations (optional)");
  Input<VectorXd>& solve_us_ = add_input<VectorXd>("solve_us", "solve time [us] (optional)");
  Input<bool>& fault_ = add_input<bool>("fault", "solver fault flag (optional)");
};

}  // namespace

void register_metrics(EntityFactory& factory) {
  factory.add<TorqueMetrics>("TorqueMetrics", "torque-tracking figures of merit of a run");
}

}  // namespace sotvsa::vsa
