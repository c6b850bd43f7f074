# compliance entity family: operational-space inverse compliance (paper sec. II-C,
# corrected in ../shared/docs/compliance.md). The math layer is plain C++ on Eigen.
sotvsa_add_library(sotvsa_compliance_math
  SOURCES
    math/task_vech.cpp
    math/support_lifting.cpp
    math/null_space_hierarchy.cpp
    math/box_qp.cpp
    math/bounded_cascade.cpp
    math/weak_joints.cpp
    math/hyperstatic_residual.cpp
    math/hyperstatic_lm.cpp
    math/hyperstatic_newton.cpp
    math/compliance_misses.cpp
    math/compliance_solver.cpp
  LIBS Eigen3::Eigen
  INCLUDE ${PROJECT_SOURCE_DIR}/entities)

# The kernel entities (the compliance plugin) over the math layer.
add_subdirectory(entity)
