#include "simulation_entities.hpp"

#include "sotvsa/kernel/plugin.hpp"

SOTVSA_PLUGIN("simulation", "whole-body simulation: WholeBodySimulator (a URDF humanoid on a flat ground with "
                            "compliant contact and friction)") {
  sotvsa::simulation::register_whole_body_simulator(factory);
}
