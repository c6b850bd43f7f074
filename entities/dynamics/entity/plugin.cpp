#include "dynamics_entities.hpp"

#include "sotvsa/kernel/plugin.hpp"

SOTVSA_PLUGIN("dynamics", "robot models from URDF and their rigid-body dynamics: RobotDynamics") {
  sotvsa::dynamics::register_robot_dynamics(factory);
}
