// VsaActuatorArray: the VSAs of a whole robot, whose links are the joints of a
// whole-body simulator (WholeBodySimulator), as a stateful entity wrapping
// vsa::ActuatorArray (motors and springs, no private link).
//
// The loop simulator -> actuators -> simulator, and the MPCs in it, without a cycle:
//
//   robot.joint_q, joint_v --> array.x_<i> --> mpc_i.x --> mpc_i.motor_accel --> array.motor_accel_<i>
//   robot.joint_q          --> array.tau   --> robot.tau
//
// The simulator's outputs are its state (they depend on no input): that breaks the loop.
// The array's outputs are functions of its own state (the motors after t ticks) and of
// the robot's joint state at the same tick t, so at tick t everything shows one instant:
// x1 = theta1 - q with theta1 and q both after t ticks. They depend on joint_q and
// joint_v, never on motor_accel; the commands are read in the sample phase and move the
// motors in the commit phase, next to the simulator's own step. The robot thus
// integrates tick t -> t+1 under tau(theta1(t) - q(t), x2(t)), explicit in the spring
// (symplectic Euler for the spring on the link: stable while sqrt(K / I) dt < 2; the
// lightest link of the HRP-2-sized model, a hand, M_jj = 4.3e-4 kg m^2, on AwAS at its
// stiffest, 2000 N m/rad, gives 0.21). tests/vsa/test_vsa_actuator_array.cpp checks
// that the graph is exactly this loop written in C++.
//
// Wiring, chosen for loops over 30 MPCs in Lua: one input and one set of outputs per
// joint i (0-based, the robot's joint order, as Selection's `start`), created when
// `models` is first set:
//   motor_accel_<i> (2) in     x_<i> (4) out: (x1, x2, x1', x2') for mpc_i.x
//   dq_<i> (1) out: q'_i for mpc_i.dq    ddq_<i> (1) out: (q'_i(t) - q'_i(t-1)) / dt, mpc_i.ddq
// and, stacked for the robot, for traces and for one VsaMpcBank: tau (N), stiffness (N),
// x (4N), ddq (N) out, and motor_accel (2N) in: (theta1'', x2'') per joint. While the
// stacked motor_accel is plugged (or set to 2N values) it is used instead of the per-joint
// ones; empty, its default (back after an unplug), leaves them in use.
// torque_lower, torque_upper (N out): the torques each actuator can reach within
// `reach_horizon` seconds at its motors' rate and acceleration limits, from its state now
// (vsa/math/reachable_torque.hpp), for a whole-body stage's time-varying torque bounds.
#include "vsa_entities.hpp"

#include "actuator_choice.hpp"

#include "vsa/math/actuator_array.hpp"
#include "vsa/math/reachable_torque.hpp"

#include "sotvsa/kernel/entity.hpp"
#include "sotvsa/kernel/graph.hpp"

#include <cmath>
#include <memory>

namespace sotvsa::vsa {
namespace {

using Eigen::VectorXd;

class VsaActuatorArrayEntity final : public Entity {
public:
  VsaActuatorArrayEntity(Graph& g, std::string name)
      : Entity(g, std::move(name), "VsaActuatorArray",
               "the VSAs of a robot: per joint two motors (acceleration commands through rate and acceleration "
               "limits) and a spring between motor 1 and the robot's joint q (from a whole-body simulator)") {
    set_stateful();
    add_parameter("models", models_,
                  "one actuator per joint, space separated (\"AwAS\", \"MACCEPA\", \"SEA\"), in the robot's joint "
                  "order; the first setting fixes the size and creates the per-joint signals",
                  {}, [this] { rebuild(); });
    add_typed_command("reset", "every joint's motors at rest, deflection 0, x2 mid-range, at the current joint_q", [this] {
      const VectorXd q = current_joint_q();
      for (int i = 0; i < array().size(); ++i) array().reset(i, 0.0, array().nominal_x2(i), q[i]);
      after_reset();
    });
    add_typed_command("rest_at_torque",
                "motors at rest at their current x2, with the deflection that gives these torques at the current "
                "joint_q (a standing robot starts in equilibrium); returns the deflections x1",
                {{"torque", "one torque per joint [N m]"}},
                [this](const VectorXd& torque) {
                  const VectorXd q = current_joint_q();
                  try {
                    array().rest_at_torque(torque, q);
                  } catch (const std::invalid_argument& e) {
                    throw Error(e.what(), this->name() + ".rest_at_torque",
                                "ask for torques within each actuator's range at its stiffness");
                  }
                  after_reset();
                  VectorXd x1(array().size());
                  for (int i = 0; i < array().size(); ++i) x1[i] = array().spring_state()(0, i);
                  return x1;
                });
    add_typed_command("model_parameter", "set a parameter of joint i's actuator (e.g. \"k\", \"x1_max\"), then reset it",
                {{"joint", "joint index (0-based)"}, {"name", "parameter name"}, {"value", "value"}},
                [this](std::int64_t i, const std::string& parameter, double value) {
                  if (i < 0 || i >= array().size())
                    throw Error("no joint " + std::to_string(i), this->name() + ".model_parameter",
                                "give an index in [0, " + std::to_string(array().size() - 1) + "]");
                  const int j = static_cast<int>(i);
                  set_model_parameter(array().model(j), this->name(), parameter, value);
                  array().reset(j, 0.0, array().nominal_x2(j), current_joint_q()[j]);
                  after_reset();
                });
    add_parameter("reach_horizon", reach_horizon_,
                  "torque_lower/upper are the torques reachable within this time [s] at the motor limits: the "
                  "whole-body stage's period + latency (2e-3: 1 kHz with 1 ms latency)",
                  [this](const double& h) {
                    if (!(h >= 0 && std::isfinite(h)))
                      throw Error("reach_horizon must be finite and >= 0 s, got " + std::to_string(h),
                                  this->name() + ".reach_horizon", "give the stage's period + latency in seconds");
                  });
    for (Output<VectorXd>* o : {&tau_, &stiffness_, &x_, &ddq_}) declare_state_output(*o);
    declare_state_output(reach_);  // and so torque_lower, torque_upper
    stacked_motor_accel_.set_default(VectorXd());  // empty: not given (set before its size is declared)
    for (OutputBase* o : std::initializer_list<OutputBase*>{&fault_, &limit_violated_}) {
      o->depends_on({&joint_q_, &joint_v_});
      o->set_time_dependent(true);
    }
  }

  void sample(Tick t) override {
    if (!array_) return;
    const int n = array_->size();
    const VectorXd& u = stacked_motor_accel_(t);
    if (stacked_motor_accel_.plugged() || u.size() != 0) {
      if (u.size() == 2 * n) command_ = u;  // same size every tick: no allocation
      else command_.setConstant(std::nan(""));  // flagged by the array, taken as 0
    } else {
      sample_joint_commands(t);
    }
    const VectorXd& v = joint_v_(t);
    if (v.size() == n) sampled_v_ = v;  // same size every tick: no allocation
  }
  void commit(Tick) override {
    if (!array_) return;
    array_->step(command_);
    previous_v_ = sampled_v_;
    ++state_serial_;
  }

private:
  void sample_joint_commands(Tick t) {
    for (int i = 0; i < array_->size(); ++i) {
      const VectorXd& u = (*motor_accel_[static_cast<std::size_t>(i)])(t);
      command_[2 * i] = u.size() == 2 ? u[0] : std::nan("");  // flagged by the array, taken as 0
      command_[2 * i + 1] = u.size() == 2 ? u[1] : std::nan("");
    }
  }
  void prepare() override {  // dt changed since configuration: same motors, new tick
    if (array_ && std::abs(array_->dt() - graph().dt()) > 1e-15) array_->set_dt(graph().dt());
  }
  ActuatorArray& array() const {
    if (!array_) throw Error("no joints yet", name(), "set " + name() + ".models = \"AwAS MACCEPA ...\" first");
    return *array_;
  }
  // Outputs of the state and the robot's joint state at the same tick.
  template <class T>
  void declare_state_output(Output<T>& o) {
    o.depends_on({&joint_q_, &joint_v_});
    o.set_time_dependent(true);
  }

  // Parse `models`, build the array (all or nothing), and on the first build create the
  // per-joint signals. A later setting must keep the number of joints: signals cannot be
  // removed while something may be plugged into them.
  void rebuild() {
    std::vector<std::unique_ptr<ActuatorModel>> models =
        make_actuator_models(models_, name(), "VsaActuatorArray", array_ ? array_->size() : 0);
    const int n = static_cast<int>(models.size());
    std::unique_ptr<ActuatorArray> array;
    try {
      array = std::make_unique<ActuatorArray>(std::move(models), graph().dt());
    } catch (const std::invalid_argument& e) {
      throw Error(e.what(), name() + ".models");
    }
    const bool first = !array_;
    array_ = std::move(array);
    if (first) create_joint_signals(n);
    command_.setZero(2 * n);
    sampled_v_.setZero(n);
    previous_v_.setZero(n);
    last_q_.setConstant(n, std::nan(""));
    last_v_.setConstant(n, std::nan(""));
    // At rest at the robot's current posture when it is wired already (else at q = 0).
    const VectorXd q = joint_q_.ready() ? current_joint_q() : VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) array_->reset(i, 0.0, array_->nominal_x2(i), q[i]);
    after_reset();
  }

  void create_joint_signals(int n) {
    joint_q_.set_shape({n, 1});
    joint_v_.set_shape({n, 1});
    // The robot's state: placeholders until plugged, not defaults (unplugged, they are unset).
    if (!joint_q_.plugged()) joint_q_.set_constant(VectorXd(VectorXd::Zero(n)));
    if (!joint_v_.plugged()) joint_v_.set_constant(VectorXd(VectorXd::Zero(n)));
    tau_.set_shape({n, 1});
    stiffness_.set_shape({n, 1});
    torque_lower_.set_shape({n, 1});
    torque_upper_.set_shape({n, 1});
    x_.set_shape({4 * n, 1});
    ddq_.set_shape({n, 1});
    stacked_motor_accel_.set_shape({2 * n, 1});
    for (int i = 0; i < n; ++i) {
      const std::string s = std::to_string(i);
      Input<VectorXd>& u = add_input<VectorXd>("motor_accel_" + s, "joint " + s + ": motor acceleration references "
                                               "(theta1'', x2''), e.g. from a VsaMpc; default 0");
      u.set_shape({2, 1});
      u.set_default(VectorXd(VectorXd::Zero(2)));
      motor_accel_.push_back(&u);
      Output<VectorXd>& x = add_output<VectorXd>("x_" + s, "joint " + s + ": spring state (x1, x2, x1', x2')",
                                                 [this, i](VectorXd& v, Tick t) {
                                                   refresh(t);
                                                   v = array_->spring_state().col(i);
                                                 });
      x.set_shape({4, 1});
      declare_state_output(x);
      Output<VectorXd>& dq = add_output<VectorXd>("dq_" + s, "joint " + s + ": link rate q' [rad/s]",
                                                  [this, i](VectorXd& v, Tick t) {
                                                    check_not_ahead(t);
                                                    v.setConstant(1, joint_v_(t).size() > i ? joint_v_(t)[i] : 0.0);
                                                  });
      dq.set_shape({1, 1});
      dq.depends_on({&joint_v_});
      Output<VectorXd>& ddq = add_output<VectorXd>(
          "ddq_" + s, "joint " + s + ": link acceleration, backward difference of joint_v over the last tick [rad/s^2]",
          [this, i](VectorXd& v, Tick t) {
            check_not_ahead(t);
            v.setConstant(1, link_accel(joint_v_(t), i));
          });
      ddq.set_shape({1, 1});
      declare_state_output(ddq);  // previous_v_ is state: time-dependent
    }
  }

  // Joint i's link acceleration over the last tick, 0 where it is unknown.
  double link_accel(const VectorXd& joint_v, int i) const {
    const double a = joint_v.size() > i ? (joint_v[i] - previous_v_[i]) / graph().dt() : 0.0;
    return std::isfinite(a) ? a : 0.0;
  }

  void after_reset() {
    previous_v_ = joint_v_.ready() ? current_joint_v() : VectorXd::Zero(array().size());
    sampled_v_ = previous_v_;
    ++state_serial_;
    touch_parameters();
  }
  VectorXd current_joint_q() { return checked(joint_q_(graph().now()), "joint_q"); }
  VectorXd current_joint_v() { return checked(joint_v_(graph().now()), "joint_v"); }
  VectorXd checked(const VectorXd& v, const char* what) const {
    if (v.size() != array().size())
      throw Error(std::string(what) + " has " + std::to_string(v.size()) + " elements, the array " +
                      std::to_string(array().size()) + " joints",
                  name() + "." + what, "plug the robot's joint state (one value per actuated joint)");
    return v;
  }

  // Evaluate the springs once per (tick, state, joint state): 30 per-joint outputs and
  // the stacked ones share one evaluation. Comparing the joint state (2N doubles) rather
  // than trusting the tick keeps it right when the robot is moved between ticks.
  void refresh(Tick t) {
    check_not_ahead(t);
    ActuatorArray& a = array();
    const VectorXd& q = joint_q_(t);
    const VectorXd& v = joint_v_(t);
    if (evaluated_serial_ == state_serial_ && q.size() == last_q_.size() && v.size() == last_v_.size() &&
        q == last_q_ && v == last_v_)
      return;
    a.evaluate(q, v);
    if (q.size() == last_q_.size()) last_q_ = q;
    if (v.size() == last_v_.size()) last_v_ = v;
    evaluated_serial_ = state_serial_;
  }
  // The state is the motors after tick now() - 1; a later tick is not computed yet.
  void check_not_ahead(Tick t) const {
    if (t > graph().now())
      throw Error("the actuators are at tick " + std::to_string(graph().now()) + "; their state at tick " +
                      std::to_string(t) + " is not computed yet",
                  name(), "run to that tick first, e.g. run{ticks = " + std::to_string(t - graph().now()) + "}");
  }
  bool any(bool ActuatorFlags::*flag) const {
    for (int i = 0; i < array().size(); ++i)
      if (array().flags(i).*flag) return true;
    return false;
  }

  std::string models_;
  std::unique_ptr<ActuatorArray> array_;
  std::vector<Input<VectorXd>*> motor_accel_;
  VectorXd command_, sampled_v_, previous_v_, last_q_, last_v_;
  std::uint64_t state_serial_ = 0, evaluated_serial_ = ~std::uint64_t{0};

  Input<VectorXd>& joint_q_ = add_input<VectorXd>("joint_q", "the robot's joint positions q (N) [rad]");
  Input<VectorXd>& joint_v_ = add_input<VectorXd>("joint_v", "the robot's joint velocities q' (N) [rad/s]");
  Input<VectorXd>& stacked_motor_accel_ = add_input<VectorXd>(
      "motor_accel", "all motor acceleration references, (theta1'', x2'') per joint (2N), e.g. from a VsaMpcBank; "
                     "while plugged (or set) it is used instead of the per-joint motor_accel_<i>; empty by default");
  Output<VectorXd>& tau_ = add_output<VectorXd>("tau", "spring torques tau(theta1 - q, x2) (N), for the robot's tau [N m]",
                                                [this](VectorXd& v, Tick t) {
                                                  refresh(t);
                                                  v = array_->torque();
                                                });
  Output<VectorXd>& stiffness_ = add_output<VectorXd>("stiffness", "spring stiffnesses K = d tau / d x1 (N) [N m/rad]",
                                                      [this](VectorXd& v, Tick t) {
                                                        refresh(t);
                                                        v = array_->stiffness();
                                                      });
  Output<VectorXd>& x_ = add_output<VectorXd>("x", "all spring states, (x1, x2, x1', x2') per joint (4N)",
                                              [this](VectorXd& v, Tick t) {
                                                refresh(t);
                                                v = array_->spring_state().reshaped();
                                              });
  Output<VectorXd>& ddq_ = add_output<VectorXd>(
      "ddq", "all link accelerations, backward differences of joint_v over the last tick (N) [rad/s^2], as ddq_<i>",
      [this](VectorXd& v, Tick t) {
        check_not_ahead(t);
        const VectorXd& jv = joint_v_(t);
        v.resize(array().size());
        for (int i = 0; i < array().size(); ++i) v[i] = link_accel(jv, i);
      });
  // The reachable torque range of every joint, both ends at once, once per tick for the
  // two outputs that read it.
  double reach_horizon_ = 2e-3;
  VectorXd reach_lower_, reach_upper_;
  Output<std::int64_t>& reach_ = add_shared_computation(
      "reach", "how many times torque_lower/upper were computed (once per tick that reads them)", [this](Tick t) {
        refresh(t);
        const ActuatorArray& a = array();
        const VectorXd& v = joint_v_(t);
        reach_lower_.resize(a.size());
        reach_upper_.resize(a.size());
        for (int i = 0; i < a.size(); ++i) {
          const double q_rate = v.size() == a.size() ? v[i] : std::nan("");  // unknown: unbounded
          const TorqueRange r = reachable_torque(a.model(i), a.spring_state().col(i), q_rate, reach_horizon_);
          reach_lower_[i] = r.lower;
          reach_upper_[i] = r.upper;
        }
      });
  Output<VectorXd>& torque_lower_ = add_output_of(
      reach_, "torque_lower", "the least torque each joint can reach within reach_horizon at its motor limits (N) [N m]",
      reach_lower_);
  Output<VectorXd>& torque_upper_ = add_output_of(
      reach_, "torque_upper",
      "the largest torque each joint can reach within reach_horizon at its motor limits (N) [N m]", reach_upper_);
  Output<bool>& fault_ = add_output<bool>("fault", "a non-finite command or joint state at the last tick (taken as 0 / "
                                          "the last outputs kept)", [this](bool& b, Tick t) {
    refresh(t);
    b = any(&ActuatorFlags::bad_command) || any(&ActuatorFlags::bad_link_state);
  });
  Output<bool>& limit_violated_ = add_output<bool>("limit_violated", "some x1 outside its limits or x2 on an end stop",
                                                   [this](bool& b, Tick t) {
    refresh(t);
    b = any(&ActuatorFlags::deflection_outside) || any(&ActuatorFlags::end_stop);
  });
};

}  // namespace

void register_actuator_array(EntityFactory& factory) {
  factory.add<VsaActuatorArrayEntity>("VsaActuatorArray",
                                      "the VSAs of a whole robot (motors and springs; the links are a whole-body "
                                      "simulator's joints)");
}

}  // namespace sotvsa::vsa
