# The simulation plugin: the WholeBodySimulator entity over the math layer (../math).
sotvsa_add_plugin(simulation SOURCES plugin.cpp whole_body_simulator_entity.cpp LIBS sotvsa_simulation_math sotvsa_dynamics_math)
