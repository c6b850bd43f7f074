// Registration functions of the lcm plugin, one per file.
#pragma once

#include "sotvsa/kernel/factory.hpp"

namespace sotvsa::lcm {
void register_publisher(EntityFactory& factory);
void register_logger(EntityFactory& factory);
void register_subscribers(EntityFactory& factory);
void register_log_player(EntityFactory& factory);
}  // namespace sotvsa::lcm
