#include "vsa/math/joint_loop.hpp"

namespace sotvsa::vsa {

JointLoop::JointLoop(const ActuatorModel& model, const VsaMpcSettings& settings, int plant_substeps,
                     LinkParameters link)
    : mpc_(model, settings), plant_(model, settings.dt, plant_substeps, link) {}

void JointLoop::reset(double x1, double x2) {
  plant_.reset(x1, x2, 0.0);
  mpc_.reset();
  sample_ = JointSample{};
}

const JointSample& JointLoop::step(double torque_ref, double stiffness_ref, double external_torque,
                                  double torque_ref_rate, double output_torque) {
  const PlantOutput& measured = plant_.output();
  VsaMpcInput in;
  in.state = measured.spring_state;
  in.torque_ref = torque_ref;
  in.torque_ref_rate = torque_ref_rate;
  in.stiffness_ref = stiffness_ref;
  in.link_rate = measured.q_rate;
  in.link_accel = feedforward_ ? measured.q_accel : 0.0;
  in.measured_torque = measured.torque;
  const VsaMpcOutput& out = mpc_.step(in);
  const PlantOutput& after = plant_.step(out.motor_accel, external_torque, output_torque);
  sample_.torque = after.torque;
  sample_.stiffness = after.stiffness;
  sample_.spring_state = after.spring_state;
  sample_.q = after.q;
  sample_.q_rate = after.q_rate;
  sample_.control = out.control;
  sample_.iterations = out.stats.iterations;
  sample_.solve_time_us = out.stats.solve_time_us;
  sample_.cost = out.stats.cost;
  sample_.fault = out.fault;
  sample_.limit_violated = after.limit_violated;
  sample_.motor_saturated = after.motor_saturated;
  return sample_;
}

}  // namespace sotvsa::vsa
