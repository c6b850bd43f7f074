// One VSA joint in closed loop: its MPC and its simulated plant, ticked together.
//
// One idea: this is, in C++, exactly the loop the graph will build from a VsaMpc and a
// VsaSimulator entity (measured spring state, link rate and link acceleration of tick
// t-1 in, motor accelerations out), so tests, benchmarks and the scenario runner share
// one definition of "the closed loop" and its unit delay. The link-acceleration
// feed-forward is the plant's last measured q'' (switchable, to show what it buys).
#pragma once

#include "vsa/math/actuator_model.hpp"
#include "vsa/math/actuator_plant.hpp"
#include "vsa/math/vsa_mpc.hpp"

#include <limits>

namespace sotvsa::vsa {

struct JointSample {
  double torque = 0.0;       // plant output after the tick
  double stiffness = 0.0;
  Eigen::Vector4d spring_state = Eigen::Vector4d::Zero();
  double q = 0.0, q_rate = 0.0;
  Eigen::Vector2d control = Eigen::Vector2d::Zero();
  int iterations = 0;
  double solve_time_us = 0.0;
  double cost = 0.0;
  bool fault = false;
  bool limit_violated = false;
  bool motor_saturated = false;
};

class JointLoop {
 public:
  JointLoop(const ActuatorModel& model, const VsaMpcSettings& settings, int plant_substeps = 1,
            LinkParameters link = LinkParameters{});

  // Plant at rest at (x1, x2), link at q = 0; MPC warm start cleared.
  void reset(double x1, double x2);
  void set_link_feedforward(bool on) { feedforward_ = on; }

  // One tick: the MPC solves from the plant's current output (its measured torque goes to
  // the MPC's torque-offset observer, used if the settings enable it), the plant
  // integrates. external_torque acts on the link, output_torque at the actuator's output
  // (ActuatorPlant::step).
  const JointSample& step(double torque_ref,
                          double stiffness_ref = std::numeric_limits<double>::quiet_NaN(),
                          double external_torque = 0.0, double torque_ref_rate = 0.0,
                          double output_torque = 0.0);

  VsaMpc& mpc() { return mpc_; }
  const VsaMpc& mpc() const { return mpc_; }
  ActuatorPlant& plant() { return plant_; }
  const JointSample& sample() const { return sample_; }

 private:
  VsaMpc mpc_;
  ActuatorPlant plant_;
  bool feedforward_ = true;
  JointSample sample_;
};

}  // namespace sotvsa::vsa
