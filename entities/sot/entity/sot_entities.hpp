// Registration functions of the sot plugin, one per entity file.
#pragma once

#include "sotvsa/kernel/factory.hpp"

namespace sotvsa::sot {
void register_torque_solver(EntityFactory& factory);
void register_task_feature(EntityFactory& factory);
void register_capture_point_com(EntityFactory& factory);
void register_joint_limit_bounds(EntityFactory& factory);
void register_com_viability_bounds(EntityFactory& factory);
}  // namespace sotvsa::sot
