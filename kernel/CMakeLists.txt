# The kernel: the signal graph, plugins, tracer and scheduler (libsotvsa_kernel, no Lua),
# and the Lua shell on top of it (libsotvsa_lua + the `sotvsa` program).
configure_file(include/sotvsa/kernel/version.hpp.in
  ${PROJECT_BINARY_DIR}/include/sotvsa/kernel/version.hpp @ONLY)

add_library(sotvsa_kernel SHARED
  src/error.cpp
  src/value.cpp
  src/signal.cpp
  src/evaluation_plan.cpp
  src/input_slab.cpp
  src/entity.cpp
  src/graph.cpp
  src/scheduler.cpp
  src/rate_groups.cpp
  src/introspection.cpp
  src/factory.cpp
  src/plugin.cpp
  src/build_config.cpp
  src/tracer.cpp
  src/work_share.cpp)
add_library(sotvsa::kernel ALIAS sotvsa_kernel)
sotvsa_warnings(sotvsa_kernel)
target_include_directories(sotvsa_kernel PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(sotvsa_kernel PUBLIC Eigen3::Eigen Threads::Threads PRIVATE ${CMAKE_DL_LIBS})
set_target_properties(sotvsa_kernel PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
  EXPORT_NAME kernel)

add_subdirectory(shell)
