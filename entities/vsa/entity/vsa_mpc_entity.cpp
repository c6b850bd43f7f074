// VsaMpc: the per-joint nonlinear MPC of the joint stage (paper §IV), as an entity
// wrapping vsa::VsaMpc. One warm-started DDP solve per tick, on demand: the `motor_accel`
// output runs it; the other outputs read that same solve.
//
// Inputs: the measured spring state x (from the simulator or the robot), the torque
// reference tau_ref, optionally a stiffness reference K_ref (NaN, the default, means
// "free stiffness": w_K = 0), the link rate dq and a link-acceleration feed-forward ddq
// (0 by default), and the measured joint torque tau for the torque-offset observer
// (`observer_rate`, off by default; NaN, the default, holds its estimate). A non-finite input or a failed solve holds a safe command and raises
// `fault`; the outputs are never NaN.
#include "vsa_entities.hpp"

#include "actuator_choice.hpp"
#include "mpc_tuning_entity.hpp"
#include "stiffness_reference.hpp"

#include "vsa/math/vsa_mpc.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <cmath>
#include <memory>

namespace sotvsa::vsa {
namespace {

using Eigen::VectorXd;

void set_scalar(VectorXd& v, double x) { v.setConstant(1, x); }

class VsaMpcEntity final : public MpcTuningEntity {
public:
  VsaMpcEntity(Graph& g, std::string name)
      : MpcTuningEntity(g, std::move(name), "VsaMpc",
               "per-joint nonlinear MPC: warm-started DDP on the spring state, tracks tau_ref (and K_ref)") {
    add_parameter("model", model_name_, "actuator the MPC predicts: \"AwAS\", \"MACCEPA\" or \"SEA\"", {},
                  [this] { rebuild(); });
    add_typed_command("diagnosis", "why the last solve faulted (\"ok\" if it did not)", [this] {
      std::string why = size_fault();
      if (why.empty()) why = describe_fault(mpc_->output());
      return why.empty() ? std::string("ok") : why;
    });
    add_typed_command("reset", "forget the warm start", [this] {
      mpc_->reset();
      last_solved_ = kNever;
      touch_parameters();
    });
    add_typed_command("model_parameter", "set a parameter of the predicted actuator (e.g. \"k\")",
                      {{"name", "parameter name"}, {"value", "value"}}, [this](const std::string& parameter, double value) {
                        set_model_parameter(*model_, this->name(), parameter, value);
                        configure();
                      });
    size_mpc_inputs(mpc_inputs_, 1);  // a value of another size is a non-finite input to the MPC (a fault)
    K_ref_.check_constants([this](const VectorXd& K) { check_stiffness_references(K, {model_.get()}, K_ref_.path()); });
    motor_accel_.set_shape({2, 1});
    control_.set_shape({2, 1});
    for (auto* o : {&tau_pred_, &K_pred_, &iterations_, &cost_, &solve_us_, &tau_offset_}) o->set_shape({1, 1});
    rebuild();
  }

private:
  // Both built before either replaces the old pair: a failure keeps the old MPC whole.
  void rebuild() {
    auto model = make_actuator_model(model_name_);
    auto mpc = std::make_unique<VsaMpc>(*model);
    model_ = std::move(model);
    mpc_ = std::move(mpc);
    configure();
  }
  void configure() override {
    w_K_ = stiffness_weight_for(*model_);
    mpc_->configure(settings_for(*model_));  // free stiffness until a finite K_ref arrives
    stiffness_mode_ = false;
    last_solved_ = kNever;
    touch_parameters();
  }
  // Stiffness weights follow whether K_ref is given (finite) at this tick; the switch
  // keeps the warm start (VsaMpc::set_stiffness_weights).
  void apply_stiffness_mode(bool with_stiffness) {
    mpc_->set_stiffness_weights(with_stiffness ? w_K_ : 0.0, with_stiffness ? 10.0 * w_K_ : 0.0);
    stiffness_mode_ = with_stiffness;
  }
  void prepare() override {
    if (mpc_->settings().dt != graph().dt()) configure();
  }

  // One solve per tick, forward in time only: the warm start and the safe plan are state,
  // so a read at an earlier tick (from the shell) returns the last solution, and a read
  // ahead of the graph's clock is refused (its measured state does not exist yet).
  void solve(Tick t) {
    if (t > graph().now())
      throw Error("the MPC can solve only up to the current tick " + std::to_string(graph().now()) +
                      ", not at tick " + std::to_string(t),
                  name(), "run to that tick first");
    if (t <= last_solved_) return;
    last_solved_ = t;
    VsaMpcInput in;
    read_mpc_inputs(mpc_inputs_, t, {&in, 1});  // a wrong size: a non-finite input, the MPC faults
    const bool with_stiffness = std::isfinite(in.stiffness_ref);
    if (with_stiffness != stiffness_mode_) apply_stiffness_mode(with_stiffness);
    mpc_->step(in);
  }
  const VsaMpcOutput& result(Tick t) {
    motor_accel_(t);  // runs the solve once per tick
    return mpc_->output();
  }

  std::string model_name_ = "AwAS";
  double w_K_ = 0.0;
  bool stiffness_mode_ = false;
  Tick last_solved_ = kNever;
  std::unique_ptr<ActuatorModel> model_;
  std::unique_ptr<VsaMpc> mpc_;

  Input<VectorXd>& x_ = add_input<VectorXd>("x", "measured spring state (x1, x2, x1', x2')");
  Input<VectorXd>& tau_ref_ = add_input<VectorXd>("tau_ref", "torque reference tau* [N m]");
  Input<VectorXd>& K_ref_ = add_input<VectorXd>("K_ref", "stiffness reference K* [N m/rad]; NaN: free stiffness");
  Input<VectorXd>& dq_ = add_input<VectorXd>("dq", "link velocity q' [rad/s] (shifts the motor-rate bounds)");
  Input<VectorXd>& ddq_ = add_input<VectorXd>("ddq", "link acceleration feed-forward q'' [rad/s^2]");
  Input<VectorXd>& tau_ref_rate_ = add_input<VectorXd>("tau_ref_rate", "d tau*/dt previewed over the horizon [N m/s]");
  Input<VectorXd>& K_ref_rate_ = add_input<VectorXd>("K_ref_rate", "d K*/dt previewed over the horizon [N m/rad/s]");
  Input<VectorXd>& tau_ = add_input<VectorXd>("tau", "measured joint torque [N m] for the torque-offset observer "
                                              "(observer_rate); default NaN (none)");
  const MpcInputs mpc_inputs_{x_, tau_ref_, K_ref_, dq_, ddq_, tau_ref_rate_, K_ref_rate_, tau_};
  Output<VectorXd>& motor_accel_ = add_output<VectorXd>("motor_accel", "motor acceleration commands (theta1'', x2'')",
                                                        [this](VectorXd& v, Tick t) {
                                                          solve(t);
                                                          v = mpc_->output().motor_accel;
                                                        });
  Output<VectorXd>& control_ = add_output<VectorXd>("control", "first control sample (x1'', x2'')",
                                                    [this](VectorXd& v, Tick t) { v = result(t).control; });
  Output<VectorXd>& tau_pred_ = add_output<VectorXd>("tau_pred", "predicted torque at the next sample [N m]",
                                                     [this](VectorXd& v, Tick t) { set_scalar(v, result(t).predicted_torque); });
  Output<VectorXd>& K_pred_ = add_output<VectorXd>("K_pred", "predicted stiffness at the next sample [N m/rad]",
                                                   [this](VectorXd& v, Tick t) { set_scalar(v, result(t).predicted_stiffness); });
  Output<VectorXd>& iterations_ = add_output<VectorXd>("iterations", "DDP iterations this tick", [this](VectorXd& v, Tick t) {
    set_scalar(v, result(t).stats.iterations);
  });
  Output<VectorXd>& cost_ = add_output<VectorXd>("cost", "cost of the solution",
                                                 [this](VectorXd& v, Tick t) { set_scalar(v, result(t).stats.cost); });
  Output<VectorXd>& solve_us_ = add_output<VectorXd>("solve_us", "solve time this tick [us]", [this](VectorXd& v, Tick t) {
    set_scalar(v, result(t).stats.solve_time_us);
  });
  Output<VectorXd>& tau_offset_ =
      add_output<VectorXd>("tau_offset", "torque-offset estimate the spring compensates [N m] (0 without observer)",
                           [this](VectorXd& v, Tick t) { set_scalar(v, result(t).disturbance_estimate); });
  Output<bool>& fault_ = add_output<bool>("fault", "true: non-finite input or failed solve, a safe command is held",
                                          [this](bool& b, Tick t) { b = result(t).fault; });
};

}  // namespace

void register_mpc(EntityFactory& factory) {
  factory.add<VsaMpcEntity>("VsaMpc", "per-joint DDP-based MPC for a VSA (paper §IV)");
}

}  // namespace sotvsa::vsa
