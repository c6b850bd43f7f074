# The compliance plugin: the ComplianceSolver entity over the math layer (../math).
sotvsa_add_plugin(compliance SOURCES plugin.cpp compliance_solver_entity.cpp held_stiffness.cpp
  LIBS sotvsa_compliance_math sotvsa_vsa_math)
