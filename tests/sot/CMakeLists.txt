# Tests of the sot family: the math layer on random systems (docs/wholebody.md sec. 10)
# and on the HRP-2-sized model, and the SotTorqueSolver entity in a graph.
foreach(t contact_dynamics hierarchy task_reference)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_sot_${t}.cpp)
    sotvsa_add_test(test_sot_${t} SOURCES test_sot_${t}.cpp LIBS sotvsa_sot_math)
  endif()
endforeach()
# The linear inverted pendulum's push bound, the capture-point CoM law and the joint-limit
# bounds (docs/hqp.md 6.8-6.10).
foreach(t linear_inverted_pendulum capture_point_law joint_limit_bounds)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.cpp)
    sotvsa_add_test(test_${t} SOURCES test_${t}.cpp LIBS sotvsa_sot_math)
  endif()
endforeach()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_sot_symmetric_eigen.cpp)
  sotvsa_add_test(test_sot_symmetric_eigen SOURCES test_sot_symmetric_eigen.cpp LIBS sotvsa_sot_math
    sotvsa_test_support)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_sot_allocation.cpp)
  sotvsa_add_test(test_sot_allocation SOURCES test_sot_allocation.cpp LIBS sotvsa_sot_math sotvsa_dynamics_math
    sotvsa_test_support)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_sot_hrp2.cpp)
  sotvsa_add_test(test_sot_hrp2 SOURCES test_sot_hrp2.cpp LIBS sotvsa_sot_math sotvsa_dynamics_math)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_sot_entity.cpp AND TARGET sotvsa_plugin_sot)
  sotvsa_add_test(test_sot_entity SOURCES test_sot_entity.cpp
    LIBS sotvsa_kernel sotvsa_sot_math sotvsa_dynamics_math sotvsa_test_support)
  if(TARGET test_sot_entity)
    add_dependencies(test_sot_entity sotvsa_plugin_sot sotvsa_plugin_dynamics sotvsa_plugin_std)
  endif()
endif()
# The CoM kept viable as acceleration bounds (docs/hqp.md 6.14): the math and its entity.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_com_viability_bounds.cpp AND TARGET sotvsa_plugin_sot)
  sotvsa_add_test(test_com_viability_bounds SOURCES test_com_viability_bounds.cpp
    LIBS sotvsa_kernel sotvsa_sot_math sotvsa_test_support)
  if(TARGET test_com_viability_bounds)
    add_dependencies(test_com_viability_bounds sotvsa_plugin_sot sotvsa_plugin_std)
  endif()
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_hqp.cpp)
  sotvsa_add_test(test_hqp SOURCES test_hqp.cpp LIBS sotvsa_sot_math sotvsa_test_support)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_hqp_hrp2.cpp)
  sotvsa_add_test(test_hqp_hrp2 SOURCES test_hqp_hrp2.cpp LIBS sotvsa_sot_math sotvsa_dynamics_math)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_constrained_id.cpp)
  sotvsa_add_test(test_constrained_id SOURCES test_constrained_id.cpp LIBS sotvsa_sot_math sotvsa_dynamics_math
    sotvsa_test_support)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_torque_rate_level.cpp)
  sotvsa_add_test(test_torque_rate_level SOURCES test_torque_rate_level.cpp LIBS sotvsa_sot_math sotvsa_test_support)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_wrench_regularisation.cpp)
  sotvsa_add_test(test_wrench_regularisation SOURCES test_wrench_regularisation.cpp LIBS sotvsa_sot_math
    sotvsa_test_support)
endif()
sotvsa_add_benchmark(bench_sot SOURCES bench_sot.cpp bench_hqp.cpp LIBS sotvsa_sot_math sotvsa_dynamics_math)

# The same stage assembled from Lua through the real shell and the real plugins.
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa AND TARGET sotvsa_plugin_sot)
  add_test(NAME sot.Lua.WholeBodyGraphFromTheShell COMMAND $<TARGET_FILE:sotvsa> tests/sot/test_sot_lua.lua
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(sot.Lua.WholeBodyGraphFromTheShell PROPERTIES LABELS sot TIMEOUT 120)
  add_test(NAME sot.Lua.ConstrainedStageFromTheShell COMMAND $<TARGET_FILE:sotvsa> tests/sot/test_sot_constrained_lua.lua
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(sot.Lua.ConstrainedStageFromTheShell PROPERTIES LABELS sot TIMEOUT 120)
  add_test(NAME sot.Lua.CapturePointLawFromTheShell COMMAND $<TARGET_FILE:sotvsa> tests/sot/test_capture_point_lua.lua
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(sot.Lua.CapturePointLawFromTheShell PROPERTIES LABELS sot TIMEOUT 120)
endif()

# The whole-body scenarios (jump.lua on ideal torque sources, on VSAs, with landing
# compliance, through a first-order hold; balance.lua) are the regression runs
# regress.jump_* and regress.balance_* (tests/regress): the scripts' own checks (a flight,
# a standing end, no MPC fault) and every figure and trace against its golden.
