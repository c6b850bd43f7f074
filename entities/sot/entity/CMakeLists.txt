# The sot plugin: thin entities over the math layer (../math).
sotvsa_add_plugin(sot SOURCES plugin.cpp sot_torque_solver_entity.cpp task_feature_entity.cpp capture_point_com_entity.cpp
  joint_limit_bounds_entity.cpp com_viability_bounds_entity.cpp
  LIBS sotvsa_sot_math)
