// The actuators of a whole robot: N VSA joints (two motors behind acceleration loops and
// a spring each) whose link is NOT theirs but a joint of a whole-body simulator.
//
// One idea: a VSA splits into what it owns and what it shares. The motors are the
// actuator's state and are integrated here exactly as ActuatorPlant integrates them
// (the same free function, integrate_motor: piecewise-constant acceleration clipped by
// the acceleration limit, rate clipped at the exact instant, x2 on hard end stops). The
// link belongs to the robot: its position q and rate q' come from outside each tick, and
// the spring is only a map from (theta1 - q, x2) to the torque that goes back to the
// robot. So this class has two calls per tick and no link dynamics:
//
//   evaluate(q, q')   the spring at the robot's current joint state:
//                     x1 = theta1 - q, x1' = theta1' - q', tau(x1, x2), K(x1, x2),
//                     the MPC's spring state (x1, x2, x1', x2');
//   step(u)           advance the motors one tick under the commands u = (theta1'', x2'').
//
// With q held fixed this is ActuatorPlant's motors and spring (an infinitely heavy
// link); tests/vsa/test_vsa_actuator_array.cpp checks it against ActuatorPlant.
//
// Model (the N actuator models, owned) vs Data (states and outputs, preallocated at
// construction): evaluate and step allocate nothing and throw nothing; a non-finite
// command is taken as 0 and a non-finite joint state keeps that joint's last outputs,
// both flagged per joint.
#pragma once

#include "vsa/math/actuator_model.hpp"

#include <Eigen/Core>

#include <memory>
#include <vector>

namespace sotvsa::vsa {

// The two motors of one joint. theta1 is an absolute motor angle (link frame of the
// robot's joint), so x1 = theta1 - q; x2 is the stiffness coordinate itself.
struct MotorState {
  double theta1 = 0.0, theta1_rate = 0.0;  // equilibrium motor [rad], [rad/s]
  double x2 = 0.0, x2_rate = 0.0;          // stiffness motor [m], [m/s]
};

// Per-joint flags, refreshed by the call named.
struct ActuatorFlags {
  bool motor_saturated = false;     // step: an acceleration or rate limit clipped the command
  bool end_stop = false;            // step: x2 hit an end stop (clamped, rate zeroed)
  bool bad_command = false;         // step: a non-finite command, taken as 0
  bool bad_link_state = false;      // evaluate: q or q' non-finite, the last outputs kept
  bool deflection_outside = false;  // evaluate: x1 outside [x1_min, x1_max]
};

class ActuatorArray {
 public:
  // One model per joint, in the robot's joint order. dt is the tick; the motors are
  // integrated in `substeps` pieces (as ActuatorPlant: exact integration makes the result
  // independent of it except for the instant an x2 end stop is detected). Throws
  // std::invalid_argument on an empty list, a null model, dt <= 0 or substeps < 1.
  ActuatorArray(std::vector<std::unique_ptr<ActuatorModel>> models, double dt, int substeps = 4);

  int size() const { return static_cast<int>(models_.size()); }
  double dt() const { return dt_; }
  // A new tick length (the graph's dt changed); the motor states are kept. Throws
  // std::invalid_argument if dt <= 0.
  void set_dt(double dt);
  int substeps() const { return substeps_; }
  const ActuatorModel& model(int i) const { return *models_[static_cast<std::size_t>(i)]; }
  // For setting a model parameter; the caller resets the joint afterwards.
  ActuatorModel& model(int i) { return *models_[static_cast<std::size_t>(i)]; }

  // --- configuration (may throw std::invalid_argument) ---
  // The middle of x2's range, or 0 when it is unbounded (SEA).
  double nominal_x2(int i) const;
  // Joint i's motors at rest with deflection x1 at link position q, stiffness coordinate
  // x2 (clamped into its range). Outputs are refreshed at (q, q' = 0).
  void reset(int i, double x1, double x2, double q);
  void set_motor_state(int i, const MotorState& s);
  // The deflection giving `torque` at stiffness coordinate x2, by bisection over x1's
  // range: tau is continuous and increasing in x1 there (AwAS, MACCEPA, SEA), so the
  // torques at the two limits bracket every reachable torque; NaN if they do not.
  double deflection_for(int i, double torque, double x2) const;
  // "Rest at torque": every joint's motors at rest, at its current x2, with the
  // deflection that gives torque[i] at link position q[i], so a standing robot starts in
  // equilibrium. All or nothing: throws (naming the joint) if one torque is out of reach.
  void rest_at_torque(const Eigen::Ref<const Eigen::VectorXd>& torque, const Eigen::Ref<const Eigen::VectorXd>& q);

  // --- per tick (no allocation, no exception) ---
  // The spring at the robot's joint state (N each).
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& q_rate);
  // One tick of the motors; motor_accel stacks (theta1'', x2'') per joint (2N).
  void step(const Eigen::Ref<const Eigen::VectorXd>& motor_accel);
  // One joint's tick (what step does for each joint).
  void step_joint(int i, double theta1_accel, double x2_accel);

  const MotorState& motors(int i) const { return motors_[static_cast<std::size_t>(i)]; }
  const ActuatorFlags& flags(int i) const { return flags_[static_cast<std::size_t>(i)]; }
  // Outputs of the last evaluate(): torque and stiffness (N), and the spring states as
  // the MPCs take them, column i = (x1, x2, x1', x2') of joint i.
  const Eigen::VectorXd& torque() const { return torque_; }
  const Eigen::VectorXd& stiffness() const { return stiffness_; }
  const Eigen::Matrix4Xd& spring_state() const { return spring_state_; }
  // Whether any joint raised a flag at its last step / evaluate.
  bool any_fault() const;

 private:
  void evaluate_joint(int i, double q, double q_rate);

  std::vector<std::unique_ptr<ActuatorModel>> models_;
  double dt_;
  int substeps_;
  std::vector<MotorState> motors_;
  std::vector<ActuatorFlags> flags_;
  Eigen::VectorXd torque_, stiffness_;
  Eigen::Matrix4Xd spring_state_;
};

}  // namespace sotvsa::vsa
