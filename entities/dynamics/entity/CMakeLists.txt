# The dynamics plugin: the RobotDynamics entity over the math layer (../math).
sotvsa_add_plugin(dynamics SOURCES plugin.cpp robot_dynamics_entity.cpp LIBS sotvsa_dynamics_math)
