// Registration functions of the dynamics plugin.
#pragma once

#include "sotvsa/kernel/factory.hpp"

namespace sotvsa::dynamics {
void register_robot_dynamics(EntityFactory& factory);
}  // namespace sotvsa::dynamics
