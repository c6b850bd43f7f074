// VsaSimulator: one simulated VSA joint (two motors behind acceleration loops, the spring,
// and a link), as a stateful entity wrapping ActuatorPlant.
//
// Its outputs are its state (they depend on no input), so the loop MPC -> simulator ->
// MPC is not a cycle: at tick t the outputs show the plant after tick t-1; in the sample
// phase the simulator reads the motor commands of tick t, and in the commit phase it
// integrates one tick.
#include "vsa_entities.hpp"

#include "actuator_choice.hpp"

#include "vsa/math/actuator_plant.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <cmath>
#include <memory>
#include <type_traits>

namespace sotvsa::vsa {
namespace {

using Eigen::VectorXd;

VectorXd scalar(double v) { return VectorXd::Constant(1, v); }  // configuration only: allocates
// In compute functions: same size every tick, so no allocation after the first.
void set_scalar(VectorXd& v, double x) { v.setConstant(1, x); }

class VsaSimulator final : public Entity {
public:
  VsaSimulator(Graph& g, std::string name)
      : Entity(g, std::move(name), "VsaSimulator",
               "a simulated VSA joint: motors (acceleration commands through rate and acceleration limits), "
               "spring, and a link I q'' = tau - b q' + tau_ext; tau = the spring's + tau_out") {
    set_stateful();
    add_parameter("model", model_name_, "actuator: \"AwAS\", \"MACCEPA\" or \"SEA\"", {}, [this] { rebuild(); });
    add_parameter("inertia", link_.inertia, "link inertia I [kg m^2]", [](const double& v) {
      if (!(v > 0 && std::isfinite(v))) throw Error("inertia must be finite and > 0", "VsaSimulator.inertia");
    }, [this] { plant_->set_link(link_); });
    add_parameter("damping", link_.damping, "link viscous damping b [N m s/rad]", [](const double& v) {
      if (!(v >= 0 && std::isfinite(v))) throw Error("damping must be finite and >= 0", "VsaSimulator.damping");
    }, [this] { plant_->set_link(link_); });
    add_parameter("substeps", substeps_, "integration sub-steps per tick", [](const std::int64_t& n) {
      if (n < 1 || n > 1000) throw Error("substeps must be in [1, 1000]", "VsaSimulator.substeps");
    }, [this] { plant_->set_substeps(static_cast<int>(substeps_)); });
    add_parameter("x1", x1_0_, "initial spring deflection x1 [rad] (applied by reset)", [](const double& v) {
      if (!std::isfinite(v)) throw Error("x1 must be finite", "VsaSimulator.x1");
    });
    add_parameter("x2", x2_0_, "initial stiffness coordinate x2 [m] (NaN: mid-range; applied by reset)",
                  [](const double& v) {
                    if (std::isinf(v)) throw Error("x2 must be finite (or NaN for mid-range)", "VsaSimulator.x2");
                  });
    add_typed_command("reset", "put the joint at rest at (x1, x2), link at q = 0", [this] { reset(); });
    add_typed_command("model_parameter", "set an actuator parameter (e.g. \"k\", \"x1_max\"), then reset",
                      {{"name", "parameter name"}, {"value", "value"}}, [this](const std::string& parameter, double value) {
                        set_model_parameter(*model_, this->name(), parameter, value);
                        reset();
                      });
    add_typed_command("rest_at_torque",
                      "choose the initial x1 so that the spring gives `torque` at the initial x2, then reset",
                      {{"torque", "[N m], within what x1's range can give"}}, [this](double torque) {
                        x1_0_ = deflection_for(torque);
                        reset();
                        return x1_0_;
                      });
    add_typed_command(
        "torque_rates",
        "the torque rate each motor gives at its rate limit where the spring holds `torque` at the initial x2: "
        "(K |x1'|max, |d tau/d x2| |x2'|max) [N m/s] (what the stiffness motor can add to a torque's rise)",
        {{"torque", "[N m], within what x1's range can give"}}, [this](double torque) {
          const auto& l = model_->limits();
          const double x2 = std::isnan(x2_0_) ? 0.5 * (l.x2_min + l.x2_max) : x2_0_;
          SpringMaps maps;
          model_->evaluate(deflection_for(torque), x2, maps, MapOrder::kGradient);
          VectorXd rates(2);
          rates << std::abs(maps.stiffness) * l.x1_rate_max, std::abs(maps.torque_gradient[1]) * l.x2_rate_max;
          return rates;
        });
    x_.set_shape({4, 1});
    motors_.set_shape({4, 1});
    for (auto* s : {&tau_, &K_, &q_, &dq_, &ddq_}) s->set_shape({1, 1});
    motor_accel_.set_shape({2, 1});
    for (auto* in : {&tau_ext_, &tau_out_}) {
      in->set_shape({1, 1});
      in->set_default(scalar(0.0));
    }
    rebuild();
  }

  void sample(Tick t) override {
    const VectorXd& u = motor_accel_(t);
    command_ = u.size() == 2 ? Eigen::Vector2d(u[0], u[1]) : Eigen::Vector2d::Zero();
    const VectorXd& e = tau_ext_(t);
    external_ = e.size() >= 1 ? e[0] : 0.0;
    const VectorXd& o = tau_out_(t);
    output_torque_ = o.size() >= 1 ? o[0] : 0.0;
  }
  void commit(Tick) override { plant_->step(command_, external_, output_torque_); }

private:
  // Both built before either replaces the old pair: a failure keeps the old joint whole.
  void rebuild() {
    auto model = make_actuator_model(model_name_);
    auto plant = std::make_unique<ActuatorPlant>(*model, graph().dt(), static_cast<int>(substeps_), link_);
    model_ = std::move(model);
    plant_ = std::move(plant);
    reset();
  }
  void reset() {
    const auto& l = model_->limits();
    const double x2 = std::isnan(x2_0_) ? 0.5 * (l.x2_min + l.x2_max) : x2_0_;
    plant_->reset(x1_0_, x2, 0.0);
    touch_parameters();
  }
  void prepare() override {
    if (std::abs(plant_->dt() - graph().dt()) > 1e-15) {  // dt changed since configuration
      plant_ = std::make_unique<ActuatorPlant>(*model_, graph().dt(), static_cast<int>(substeps_), link_);
      reset();
    }
  }
  // Bisection on tau(x1) over x1's range (tau is monotone in x1 for these actuators).
  double deflection_for(double torque) const {
    const auto& l = model_->limits();
    const double x2 = std::isnan(x2_0_) ? 0.5 * (l.x2_min + l.x2_max) : x2_0_;
    double lo = l.x1_min, hi = l.x1_max;
    if (!(model_->torque(lo, x2) <= torque && torque <= model_->torque(hi, x2)))
      throw Error("the spring cannot give " + std::to_string(torque) + " N m at x2 = " + std::to_string(x2), name(),
                  "ask for a torque within the actuator's range at that stiffness");
    for (int i = 0; i < 100; ++i) {
      const double mid = 0.5 * (lo + hi);
      (model_->torque(mid, x2) < torque ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }
  const PlantOutput& out() const { return plant_->output(); }
  // The state is the plant after tick now() - 1: reading it at a later tick would label
  // it with a time it has not reached.
  void check_not_ahead(Tick t) const {
    if (t > graph().now())
      throw Error("the simulator is at tick " + std::to_string(graph().now()) + "; its state at tick " +
                      std::to_string(t) + " is not computed yet",
                  name(), "run to that tick first, e.g. run{ticks = " + std::to_string(t - graph().now()) + "}");
  }
  // A state output of one field of the plant's output: a flag, or a scalar as a 1-vector.
  template <class Field>
  Output<std::conditional_t<std::is_same_v<Field, bool>, bool, VectorXd>>& plant_output(const std::string& name,
                                                                                       const std::string& doc,
                                                                                       Field PlantOutput::*field) {
    using Value = std::conditional_t<std::is_same_v<Field, bool>, bool, VectorXd>;
    return add_state_output<Value>(name, doc, [this, field](Value& v, Tick t) {
      check_not_ahead(t);
      if constexpr (std::is_same_v<Field, bool>) v = out().*field;
      else set_scalar(v, out().*field);
    });
  }

  std::string model_name_ = "AwAS";
  std::unique_ptr<ActuatorModel> model_;
  std::unique_ptr<ActuatorPlant> plant_;
  LinkParameters link_;
  std::int64_t substeps_ = 1;
  double x1_0_ = 0.0, x2_0_ = std::nan("");
  Eigen::Vector2d command_ = Eigen::Vector2d::Zero();
  double external_ = 0.0, output_torque_ = 0.0;

  Input<VectorXd>& motor_accel_ = add_input<VectorXd>("motor_accel", "motor acceleration references (theta1'', x2'')");
  Input<VectorXd>& tau_ext_ = add_input<VectorXd>("tau_ext", "external torque on the link [N m] (default 0)");
  Input<VectorXd>& tau_out_ = add_input<VectorXd>(
      "tau_out", "torque at the actuator's output, in parallel with the spring [N m] (default 0): it acts on the "
                 "link and is in the measured torque tau, but not in the spring law (paper A.3's disturbance)");
  // Its state: the plant after tick now() - 1 (see the header comment).
  Output<VectorXd>& x_ =
      add_state_output<VectorXd>("x", "spring state (x1, x2, x1', x2')", [this](VectorXd& v, Tick t) {
        check_not_ahead(t);
        v = out().spring_state;
      });
  Output<VectorXd>& tau_ =
      plant_output("tau", "measured joint torque: the spring's + tau_out [N m]", &PlantOutput::torque);
  Output<VectorXd>& K_ = plant_output("K", "output stiffness [N m/rad]", &PlantOutput::stiffness);
  Output<VectorXd>& q_ = plant_output("q", "link position [rad]", &PlantOutput::q);
  Output<VectorXd>& dq_ = plant_output("dq", "link velocity [rad/s]", &PlantOutput::q_rate);
  Output<VectorXd>& ddq_ = plant_output("ddq", "link acceleration [rad/s^2]", &PlantOutput::q_accel);
  Output<VectorXd>& motors_ =
      add_state_output<VectorXd>("motors", "(theta1, theta1', x2, x2') of the motors", [this](VectorXd& v, Tick t) {
        check_not_ahead(t);
        const PlantState& s = plant_->state();
        v.resize(4);
        v << s.theta1, s.theta1_rate, s.x2, s.x2_rate;
      });
  Output<bool>& saturated_ =
      plant_output("saturated", "a motor limit clipped the command last tick", &PlantOutput::motor_saturated);
  Output<bool>& limit_violated_ =
      plant_output("limit_violated", "x1 outside its limits or x2 on an end stop", &PlantOutput::limit_violated);
};

}  // namespace

void register_simulator(EntityFactory& factory) {
  factory.add<VsaSimulator>("VsaSimulator", "simulated VSA joint (AwAS, MACCEPA or SEA) with a link");
}

}  // namespace sotvsa::vsa
