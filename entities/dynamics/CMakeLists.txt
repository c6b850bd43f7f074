# Robot dynamics: the math layer (rigid-body algorithms on Eigen, URDF models through
# urdfdom), without kernel dependency. The entity wrapper will sit beside it.
find_package(urdfdom REQUIRED)          # Debian 12: liburdfdom-dev 3.0.1, CMake config
find_library(SOTVSA_TINYXML_LIBRARY tinyxml REQUIRED)  # urdfdom's XML parser (its API uses it)

sotvsa_add_library(sotvsa_dynamics_math
  SOURCES
    math/model.cpp
    math/data.cpp
    math/urdf.cpp
    math/configuration.cpp
    math/kinematics.cpp
    math/jacobian.cpp
    math/rnea.cpp
    math/crba.cpp
    math/cholesky.cpp
    math/aba.cpp
    math/center_of_mass.cpp
    math/centroidal.cpp
    math/energy.cpp
  LIBS Eigen3::Eigen
  INCLUDE ${PROJECT_SOURCE_DIR}/entities)
target_link_libraries(sotvsa_dynamics_math PRIVATE urdfdom::urdfdom_model
  ${SOTVSA_TINYXML_LIBRARY} ${console_bridge_LIBRARIES})
target_include_directories(sotvsa_dynamics_math SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
# The algorithms call small inline helpers (spatial algebra, joint transforms) from
# several files; in a shared library, g++ would otherwise route calls to any that it did
# not inline through the PLT (semantic interposition) and refuse to inline across them.
target_compile_options(sotvsa_dynamics_math PRIVATE -fno-semantic-interposition
  -fvisibility-inlines-hidden)

# The kernel entity (the dynamics plugin) over the math layer.
add_subdirectory(entity)
