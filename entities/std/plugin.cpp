#include "std_entities.hpp"

#include "sotvsa/kernel/plugin.hpp"

SOTVSA_PLUGIN("std", "constants, sums, gains, selections, concatenations, unit delays, integrators, "
                     "reference generators (step, pulse train, polynomial segment, sine), a first-order hold, and a "
                     "sequencer of phases") {
  sotvsa::std_entities::register_vector_math(factory);
  sotvsa::std_entities::register_delays(factory);
  sotvsa::std_entities::register_generators(factory);
  sotvsa::std_entities::register_holds(factory);
  sotvsa::std_entities::register_sequencer(factory);
}
