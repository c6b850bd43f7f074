// Registration functions of the std plugin, one per file.
#pragma once

#include "sotvsa/kernel/factory.hpp"

namespace sotvsa::std_entities {
void register_vector_math(EntityFactory& factory);
void register_delays(EntityFactory& factory);
void register_generators(EntityFactory& factory);
void register_holds(EntityFactory& factory);
void register_sequencer(EntityFactory& factory);
}  // namespace sotvsa::std_entities
