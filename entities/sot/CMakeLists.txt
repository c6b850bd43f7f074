# sot entity family: the whole-body torque stage. The math layer (contact-consistent
# dynamics, the strict torque hierarchy, task references) is plain C++ on Eigen; the
# kernel entities that wrap it are in entity/.
sotvsa_add_library(sotvsa_sot_math
  SOURCES
    math/jacobi_svd.cpp
    math/symmetric_eigen.cpp
    math/contact_dynamics.cpp
    math/torque_hierarchy.cpp
    math/whole_body_inverse_dynamics.cpp
    math/task_reference.cpp
    math/hierarchical_qp.cpp
    math/hqp_warm_start.cpp
    math/constrained_inverse_dynamics.cpp
    math/linear_inverted_pendulum.cpp
    math/capture_point_law.cpp
    math/joint_limit_bounds.cpp
    math/com_viability_bounds.cpp
  LIBS Eigen3::Eigen
  INCLUDE ${PROJECT_SOURCE_DIR}/entities)

# The kernel entities (the sot plugin) over the math layer.
add_subdirectory(entity)
