#include "sot_entities.hpp"

#include "sotvsa/kernel/plugin.hpp"

SOTVSA_PLUGIN("sot", "whole-body torque stage: SotTorqueSolver (contact-consistent inverse dynamics, strict task "
                     "hierarchy), TaskFeature (PD desired task accelerations), CapturePointCom (a capture-point CoM law), JointLimitBounds (joint limits as acceleration bounds), ComViabilityBounds (the CoM kept viable as acceleration bounds)") {
  sotvsa::sot::register_torque_solver(factory);
  sotvsa::sot::register_task_feature(factory);
  sotvsa::sot::register_capture_point_com(factory);
  sotvsa::sot::register_joint_limit_bounds(factory);
  sotvsa::sot::register_com_viability_bounds(factory);
}
