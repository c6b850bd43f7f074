# vsa entity family. The math layer (actuator models, plant, DDP, MPC) is plain C++ on
# Eigen; the kernel entities that wrap it come later in this folder.
sotvsa_add_library(sotvsa_vsa_math
  SOURCES
    math/actuator_model.cpp
    math/awas_model.cpp
    math/maccepa_model.cpp
    math/actuator_plant.cpp
    math/actuator_array.cpp
    math/vsa_problem.cpp
    math/vsa_mpc.cpp
    math/joint_loop.cpp
    math/tracking_metrics.cpp
  LIBS Eigen3::Eigen
  INCLUDE ${PROJECT_SOURCE_DIR}/entities)
# The MPC's knot functions call each other across files of this library; without this,
# g++ must route those calls through the PLT (semantic interposition) and may not inline
# them, which costs a call per knot and per cost term.
target_compile_options(sotvsa_vsa_math PRIVATE -fno-semantic-interposition
  -fvisibility-inlines-hidden)

# The kernel entities (the vsa plugin) over the math layer.
add_subdirectory(entity)
