# Tests and benchmarks of the rigid-body dynamics math library (entities/dynamics/math).
foreach(t urdf configuration kinematics dynamics conservation hand_computed armature allocation)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_dynamics_${t}.cpp)
    sotvsa_add_test(test_dynamics_${t} SOURCES test_dynamics_${t}.cpp LIBS sotvsa_dynamics_math sotvsa_test_support)
  endif()
endforeach()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_dynamics.cpp)
  sotvsa_add_benchmark(bench_dynamics SOURCES bench_dynamics.cpp LIBS sotvsa_dynamics_math)
endif()
# The RobotDynamics entity's model options (inertia policy, armature, joint indices),
# in C++ and from the shell.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_dynamics_entity.cpp AND TARGET sotvsa_plugin_dynamics)
  sotvsa_add_test(test_dynamics_entity SOURCES test_dynamics_entity.cpp LIBS sotvsa_kernel sotvsa_dynamics_math)
  if(TARGET test_dynamics_entity)
    add_dependencies(test_dynamics_entity sotvsa_plugin_dynamics)
  endif()
endif()
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa AND TARGET sotvsa_plugin_dynamics)
  add_test(NAME dynamics.Lua.ModelOptionsFromTheShell COMMAND $<TARGET_FILE:sotvsa> tests/dynamics/dynamics_from_lua.lua
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(dynamics.Lua.ModelOptionsFromTheShell PROPERTIES LABELS dynamics TIMEOUT 60)
endif()
# The URDF tests walk urdfdom's own tree too (the order Pinocchio numbers joints in).
if(TARGET test_dynamics_urdf)
  find_package(urdfdom REQUIRED)
  target_link_libraries(test_dynamics_urdf PRIVATE urdfdom::urdfdom_model ${SOTVSA_TINYXML_LIBRARY})
  target_include_directories(test_dynamics_urdf SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
endif()
