#include "mpc_tuning_entity.hpp"

#include "sotvsa/kernel/graph.hpp"

#include <cmath>

namespace sotvsa::vsa {

MpcTuningEntity::MpcTuningEntity(Graph& g, std::string name, std::string class_name, std::string doc)
    : Entity(g, std::move(name), class_name, std::move(doc)) {
  const std::string where = class_name + ".";
  add_parameter("horizon", horizon_, "prediction horizon [samples] (paper: 25 = 2.5 ms)",
                [where](const std::int64_t& n) {
                  if (n < 1 || n > VsaProblem::max_horizon)
                    throw Error("horizon must be in [1, " + std::to_string(VsaProblem::max_horizon) + "]",
                                where + "horizon");
                }, [this] { configure(); });
  add_parameter("max_iterations", max_iterations_, "DDP iterations per tick at most (paper: 50)",
                [where](const std::int64_t& n) {
                  if (n < 1) throw Error("max_iterations must be >= 1", where + "max_iterations");
                }, [this] { configure(); });
  add_parameter("max_passes", max_passes_,
                "DDP backward passes per tick at most (each with its line search), 0: no cap (the default). A "
                "count, not a time, so a run's result does not depend on timing. In VsaMpcBank it caps each lane "
                "group: the bank's tick runs at most lane groups x max_passes passes (see group_passes); a capped "
                "solve keeps its last accepted plan",
                [where](const std::int64_t& n) {
                  if (n < 0 || n > 1000000)
                    throw Error("max_passes must be in [0, 1000000] (0: no cap), got " + std::to_string(n),
                                where + "max_passes",
                                "give the backward passes a tick may take, e.g. 2 (scripts/wholebody/hrp2.lua: "
                                "joint_stage's max_passes)");
                }, [this] { configure(); });
  add_parameter("bandwidth", bandwidth_, "closed-loop bandwidth the default weights are sized for [rad/s]",
                [where](const double& b) {
                  if (!(b > 0 && std::isfinite(b))) throw Error("bandwidth must be finite and > 0", where + "bandwidth");
                }, [this] { configure(); });
  add_parameter("w_K", stiffness_weight_,
                "stiffness-error weight where K_ref is finite (NaN: 10 / K0^2, a 10 % error costs ~0.3 N m)",
                [where](const double& w) {
                  if (!(std::isnan(w) || (w >= 0 && std::isfinite(w))))
                    throw Error("w_K must be finite and >= 0 (or NaN for the default)", where + "w_K");
                }, [this] { configure(); });
  add_parameter("accel_curvature", accel_curvature_,
                "c of the smooth part of the stiffness motor's acceleration barrier (0: the C^2 barrier alone, "
                "whose flat onset makes Newton creep; entities/vsa/README.md)",
                [where](const double& c) {
                  if (!(c >= 0 && std::isfinite(c)))
                    throw Error("accel_curvature must be finite and >= 0", where + "accel_curvature");
                }, [this] { configure(); });
  add_parameter("feedforward", feedforward_, "add the ddq input to the motor-1 commands (link motion)");
  add_parameter("observer_rate", observer_rate_,
                "bandwidth L [1/s] of the torque-offset observer (0: off, the default): the offset between the "
                "measured torque (input tau) and the spring model's at the measured state, filtered at L, is "
                "subtracted from tau_ref, so a constant torque disturbance leaves no steady error",
                [where](const double& r) {
                  if (!(r >= 0 && std::isfinite(r)))
                    throw Error("observer_rate must be finite and >= 0 [1/s] (0: off), got " + std::to_string(r),
                                where + "observer_rate", "give e.g. 1000 (a time constant of 1 ms)");
                }, [this] { configure(); });
}

bool MpcTuningEntity::inputs_sized(std::initializer_list<InputSize> inputs) {
  wrong_input_ = nullptr;
  for (const InputSize& in : inputs)
    if (in.given != in.expected) {
      wrong_input_ = &in.input;
      wrong_given_ = in.given;
      wrong_expected_ = in.expected;
      return false;
    }
  return true;
}

void MpcTuningEntity::size_mpc_inputs(const MpcInputs& in, Eigen::Index n) {
  in.x.set_shape({4 * n, 1});
  for (auto* i : {&in.tau_ref, &in.K_ref, &in.dq, &in.ddq, &in.tau_ref_rate, &in.K_ref_rate, &in.tau})
    i->set_shape({n, 1});
  for (auto* i : {&in.x, &in.tau_ref, &in.K_ref, &in.dq, &in.ddq, &in.tau_ref_rate, &in.K_ref_rate, &in.tau})
    i->set_entity_checks_size(true);
  in.K_ref.set_default(Eigen::VectorXd::Constant(n, std::nan("")));
  if (!in.dq.plugged()) in.dq.set_constant(Eigen::VectorXd::Zero(n));
  in.ddq.set_default(Eigen::VectorXd::Zero(n));
  in.tau_ref_rate.set_default(Eigen::VectorXd::Zero(n));
  in.K_ref_rate.set_default(Eigen::VectorXd::Zero(n));
  in.tau.set_default(Eigen::VectorXd::Constant(n, std::nan("")));
}

bool MpcTuningEntity::read_mpc_inputs(const MpcInputs& in, Tick t, std::span<VsaMpcInput> joints) {
  const auto n = static_cast<Eigen::Index>(joints.size());
  const Eigen::VectorXd& x = in.x(t);
  const Eigen::VectorXd& tau = in.tau_ref(t);
  const Eigen::VectorXd& K = in.K_ref(t);
  const Eigen::VectorXd& dq = in.dq(t);
  const Eigen::VectorXd& ddq = in.ddq(t);
  const Eigen::VectorXd& rate = in.tau_ref_rate(t);
  const Eigen::VectorXd& K_rate = in.K_ref_rate(t);
  const Eigen::VectorXd& measured = in.tau(t);
  const bool sized = inputs_sized({{in.x, x.size(), 4 * n}, {in.tau_ref, tau.size(), n}, {in.K_ref, K.size(), n},
                                   {in.dq, dq.size(), n}, {in.ddq, ddq.size(), n},
                                   {in.tau_ref_rate, rate.size(), n}, {in.K_ref_rate, K_rate.size(), n},
                                   {in.tau, measured.size(), n}});
  for (Eigen::Index j = 0; j < n; ++j) {
    VsaMpcInput& m = joints[static_cast<std::size_t>(j)];
    if (!sized) {
      m.state.setConstant(std::nan(""));
      m.torque_ref = std::nan("");
      continue;
    }
    m.state = x.segment<4>(4 * j);
    m.torque_ref = tau[j];
    m.torque_ref_rate = rate[j];
    m.stiffness_ref = K[j];
    m.stiffness_ref_rate = K_rate[j];
    m.link_rate = dq[j];
    m.link_accel = feedforward_ ? ddq[j] : 0.0;
    m.measured_torque = measured[j];
  }
  return sized;
}

std::string MpcTuningEntity::size_fault() const {
  if (!wrong_input_) return "";
  const std::string source = wrong_input_->source() ? wrong_input_->source()->path() : "its constant";
  return "input " + wrong_input_->path() + " got a vector[" + std::to_string(wrong_given_) + "] from " + source +
         " but needs a vector[" + std::to_string(wrong_expected_) +
         "]: the MPC holds a safe command; plug an output of that size (a Selection picks elements)";
}

VsaMpcSettings MpcTuningEntity::settings_for(const ActuatorModel& model) const {
  VsaMpcSettings s;
  s.horizon = static_cast<int>(horizon_);
  s.max_iterations = static_cast<int>(max_iterations_);
  s.max_passes = static_cast<int>(max_passes_);
  s.dt = graph().dt();
  s.weights = default_weights(model, bandwidth_);
  s.weights.accel_barrier_curvature[1] = accel_curvature_;
  s.disturbance_observer_rate = observer_rate_;
  return s;
}

double MpcTuningEntity::stiffness_weight_for(const ActuatorModel& model) const {
  if (!std::isnan(stiffness_weight_)) return stiffness_weight_;
  const ActuatorLimits& l = model.limits();
  const double k0 = model.stiffness(0.0, 0.5 * (l.x2_min + l.x2_max));
  return 10.0 / (k0 * k0);
}

}  // namespace sotvsa::vsa
