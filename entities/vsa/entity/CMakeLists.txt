# The vsa plugin: thin entities over the math layer (../math).
sotvsa_add_plugin(vsa SOURCES
  plugin.cpp
  actuator_choice.cpp
  stiffness_reference.cpp
  vsa_simulator_entity.cpp
  mpc_tuning_entity.cpp
  vsa_mpc_entity.cpp
  vsa_mpc_bank_entity.cpp
  tracking_metrics_entity.cpp
  vsa_actuator_array_entity.cpp
  LIBS sotvsa_vsa_math)
