// Registration functions of the simulation plugin, one per entity file.
#pragma once

#include "sotvsa/kernel/factory.hpp"

namespace sotvsa::simulation {
void register_whole_body_simulator(EntityFactory& factory);
}  // namespace sotvsa::simulation
