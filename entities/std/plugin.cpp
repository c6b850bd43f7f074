#include "std_entities.hpp"

#include "sotvsa/kernel/plugin.hpp"

SOTVSA_PLUGIN("std", "constants, sums, gains, selections, concatenations, unit delays, integrators, "
                     "and reference generators (step, pulse train, polynomial segment, sine)") {
  sotvsa::std_entities::register_vector_math(factory);
  sotvsa::std_entities::register_delays(factory);
  sotvsa::std_entities::register_generators(factory);
}
