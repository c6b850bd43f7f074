# Whole-body simulation: a free-floating robot with compliant ground contact at its sole
# corners (the plant of the whole-body jump). The math layer is plain C++ on Eigen over
# the dynamics library; the entity (the `simulation` plugin) sits in entity/.
sotvsa_add_library(sotvsa_simulation_math
  SOURCES
    math/ground_contact.cpp
    math/whole_body_simulator.cpp
  LIBS sotvsa_dynamics_math Eigen3::Eigen
  INCLUDE ${PROJECT_SOURCE_DIR}/entities)

add_subdirectory(entity)
