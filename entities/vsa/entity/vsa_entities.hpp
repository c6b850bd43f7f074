// Registration functions of the vsa plugin, one per entity file.
#pragma once

#include "sotvsa/kernel/factory.hpp"

namespace sotvsa::vsa {
void register_simulator(EntityFactory& factory);
void register_mpc(EntityFactory& factory);
void register_mpc_bank(EntityFactory& factory);
void register_metrics(EntityFactory& factory);
void register_actuator_array(EntityFactory& factory);
}  // namespace sotvsa::vsa
