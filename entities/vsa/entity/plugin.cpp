#include "vsa_entities.hpp"

#include "sotvsa/kernel/plugin.hpp"

SOTVSA_PLUGIN("vsa", "variable-stiffness joints: VsaMpc (per-joint DDP MPC), VsaMpcBank (a robot's MPCs in SIMD "
                     "lockstep), VsaSimulator (AwAS, MACCEPA, SEA with a link), VsaActuatorArray (the VSAs of a "
                     "whole-body robot), TorqueMetrics, TorqueMetricsBank") {
  sotvsa::vsa::register_simulator(factory);
  sotvsa::vsa::register_mpc(factory);
  sotvsa::vsa::register_mpc_bank(factory);
  sotvsa::vsa::register_metrics(factory);
  sotvsa::vsa::register_actuator_array(factory);
}
