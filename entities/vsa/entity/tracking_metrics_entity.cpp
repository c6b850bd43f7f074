// TorqueMetrics: records a reference and an output (and, if plugged, the MPC's iterations,
// solve time and fault flag) at every tick into preallocated buffers, and reports the
// paper's figures of merit through commands after the run (vsa/math/tracking_metrics).
#include "vsa_entities.hpp"

#include "vsa/math/tracking_metrics.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

namespace sotvsa::vsa {
namespace {

using Eigen::VectorXd;

class TorqueMetrics final : public Entity {
public:
  TorqueMetrics(Graph& g, std::string name)
      : Entity(g, std::move(name), "TorqueMetrics",
               "records ref and out each tick; reports rise time, overshoot, errors, recovery, solver load") {
    set_stateful();
    add_parameter("capacity", capacity_, "samples kept (preallocated before the run)", [](const std::int64_t& c) {
      if (c < 1) throw Error("capacity must be >= 1", "TorqueMetrics.capacity");
    });
    for (auto* in : {&ref_in_, &out_in_, &iterations_, &solve_us_}) in->set_shape({1, 1});
    iterations_.set_default(VectorXd::Zero(1));
    solve_us_.set_default(VectorXd::Zero(1));
    fault_.set_default(false);
    add_command("clear", "forget what was recorded", {}, [this](const std::vector<Value>&) {
      clear();
      return std::optional<Value>{};
    });
    add_command("samples", "number of samples recorded", {}, [this](const std::vector<Value>&) {
      return std::optional<Value>(static_cast<std::int64_t>(time_.size()));
    });
    add_command("steps", "one row per reference step: time, from, to, rise time (-1: never), overshoot, settle error",
                {{"threshold", ValueType::Double, "a jump of the reference larger than this is a step"}},
                [this](const std::vector<Value>& a) -> std::optional<Value> {
                  const auto steps = step_metrics(time_, ref_, out_, std::get<double>(a[0]));
                  Eigen::MatrixXd m(static_cast<Eigen::Index>(steps.size()), 6);
                  for (std::size_t i = 0; i < steps.size(); ++i)
                    m.row(static_cast<Eigen::Index>(i)) << steps[i].time, steps[i].from, steps[i].to,
                        steps[i].rise_time, steps[i].overshoot, steps[i].settle_error;
                  return Value(m);
                });
    add_command("errors", "RMS and peak |out - ref| over [t0, t1]",
                {{"t0", ValueType::Double, "from [s]"}, {"t1", ValueType::Double, "to [s]"}},
                [this](const std::vector<Value>& a) -> std::optional<Value> {
                  const auto e = error_metrics(time_, ref_, out_, std::get<double>(a[0]), std::get<double>(a[1]));
                  Eigen::VectorXd v(2);
                  v << e.rms, e.peak;
                  return Value(v);
                });
    add_command("recovery", "time after t_event until |out - ref| stays within band (-1: never)",
                {{"t_event", ValueType::Double, "[s]"}, {"band", ValueType::Double, "[N m]"}},
                [this](const std::vector<Value>& a) -> std::optional<Value> {
                  return Value(recovery_time(time_, ref_, out_, std::get<double>(a[0]), std::get<double>(a[1])));
                });
    add_command("solver", "mean and max iterations, mean and max solve time [us], faults", {},
                [this](const std::vector<Value>&) -> std::optional<Value> {
                  const auto s = solver_metrics(iters_, solve_, faults_);
                  Eigen::VectorXd v(5);
                  v << s.mean_iterations, s.max_iterations, s.mean_solve_us, s.max_solve_us, s.faults;
                  return Value(v);
                });
    add_command("dropped", "samples not recorded because the capacity was full", {},
                [this](const std::vector<Value>&) { return std::optional<Value>(dropped_); });
  }

  void prepare() override {
    const auto n = static_cast<std::size_t>(capacity_);
    time_.reserve(n);
    ref_.reserve(n);
    out_.reserve(n);
    iters_.reserve(n);
    solve_.reserve(n);
    faults_.reserve(n);
  }
  void sample(Tick t) override {
    if (time_.size() >= static_cast<std::size_t>(capacity_) || time_.size() == time_.capacity()) {
      ++dropped_;
      return;
    }
    time_.push_back(static_cast<double>(t) * graph().dt());
    ref_.push_back(ref_in_(t)[0]);
    out_.push_back(out_in_(t)[0]);
    iters_.push_back(static_cast<int>(iterations_(t)[0]));
    solve_.push_back(solve_us_(t)[0]);
    faults_.push_back(fault_(t));
  }

private:
  void clear() {
    time_.clear();
    ref_.clear();
    out_.clear();
    iters_.clear();
    solve_.clear();
    faults_.clear();
    dropped_ = 0;
  }

  std::int64_t capacity_ = 200'000;  // 20 s at 10 kHz
  std::int64_t dropped_ = 0;
  std::vector<double> time_, ref_, out_, solve_;
  std::vector<int> iters_;
  std::vector<bool> faults_;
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
