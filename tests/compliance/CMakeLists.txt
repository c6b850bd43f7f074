# Tests of the compliance family: the math layer against independent references
# (compliance_references.hpp) and the ComplianceSolver entity in a graph.
set(COMPLIANCE_MATH_TESTS weak_joints worked_example random bounded hyperstatic allocation setup hrp2 newton cold misses)
foreach(t ${COMPLIANCE_MATH_TESTS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_compliance_${t}.cpp)
    sotvsa_add_test(test_compliance_${t} SOURCES test_compliance_${t}.cpp LIBS sotvsa_compliance_math sotvsa_test_support)
  endif()
endforeach()
foreach(t hrp2 newton misses weak_joints)
  if(TARGET test_compliance_${t})
    target_link_libraries(test_compliance_${t} PRIVATE sotvsa_dynamics_math)
  endif()
endforeach()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_compliance_entity.cpp)
  sotvsa_add_test(test_compliance_entity SOURCES test_compliance_entity.cpp LIBS sotvsa_kernel sotvsa_compliance_math
    sotvsa_test_headers)
  add_dependencies(test_compliance_entity sotvsa_plugin_compliance sotvsa_plugin_std)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_compliance.cpp)
  sotvsa_add_benchmark(bench_compliance SOURCES bench_compliance.cpp LIBS sotvsa_compliance_math sotvsa_dynamics_math
    sotvsa_test_headers)
endif()
# The README's Lua use, through the shell (needs the dynamics and compliance plugins).
if(TARGET sotvsa)
  add_test(NAME compliance.lua_from_the_shell COMMAND $<TARGET_FILE:sotvsa> tests/compliance/compliance_from_lua.lua
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(compliance.lua_from_the_shell PROPERTIES LABELS compliance)
endif()
# The reachable bounds: the torque bound in the math layer and the stiffness each VSA holds
# inside its MPC's barrier (compiled from the plugin's source, over the vsa math).
if(TARGET sotvsa_vsa_math)
  sotvsa_add_test(test_compliance_reach SOURCES test_compliance_reach.cpp
    ${PROJECT_SOURCE_DIR}/entities/compliance/entity/held_stiffness.cpp
    LIBS sotvsa_compliance_math sotvsa_vsa_math sotvsa_test_support)
endif()
