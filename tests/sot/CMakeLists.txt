# Tests of the sot family: the math layer on random systems (docs/wholebody.md sec. 10)
# and on the HRP-2-sized model, and the SotTorqueSolver entity in a graph.

# sot_test(name LIBS ... [PLUGINS ...]): the program <name>.cpp of this folder, when the file
# is there; with PLUGINS (entity families it loads), only when they are built, and built first.
function(sot_test name)
  cmake_parse_arguments(A "" "" "LIBS;PLUGINS" ${ARGN})
  list(TRANSFORM A_PLUGINS PREPEND sotvsa_plugin_)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
    return()
  endif()
  foreach(plugin IN LISTS A_PLUGINS)
    if(NOT TARGET ${plugin})
      return()
    endif()
  endforeach()
  sotvsa_add_test(${name} SOURCES ${name}.cpp LIBS ${A_LIBS})
  if(A_PLUGINS AND TARGET ${name})
    add_dependencies(${name} ${A_PLUGINS})
  endif()
endfunction()

foreach(t contact_dynamics hierarchy task_reference)
  sot_test(test_sot_${t} LIBS sotvsa_sot_math sotvsa_test_headers)
endforeach()
# The linear inverted pendulum's push bound, the capture-point CoM law and the joint-limit
# bounds (docs/hqp.md 6.8-6.10).
foreach(t linear_inverted_pendulum capture_point_law joint_limit_bounds)
  sot_test(test_${t} LIBS sotvsa_sot_math sotvsa_test_headers)
endforeach()
sot_test(test_sot_symmetric_eigen LIBS sotvsa_sot_math sotvsa_test_support)
sot_test(test_sot_allocation LIBS sotvsa_sot_math sotvsa_dynamics_math sotvsa_test_support)
sot_test(test_sot_hrp2 LIBS sotvsa_sot_math sotvsa_dynamics_math)
sot_test(test_sot_entity LIBS sotvsa_kernel sotvsa_sot_math sotvsa_dynamics_math sotvsa_test_support
  PLUGINS sot dynamics std)
# The CoM kept viable as acceleration bounds (docs/hqp.md 6.14): the math and its entity.
sot_test(test_com_viability_bounds LIBS sotvsa_kernel sotvsa_sot_math sotvsa_test_support PLUGINS sot std)
sot_test(test_hqp LIBS sotvsa_sot_math sotvsa_test_support)
sot_test(test_hqp_hrp2 LIBS sotvsa_sot_math sotvsa_dynamics_math)
sot_test(test_constrained_id LIBS sotvsa_sot_math sotvsa_dynamics_math sotvsa_test_support)
sot_test(test_torque_rate_level LIBS sotvsa_sot_math sotvsa_test_support)
sot_test(test_wrench_regularisation LIBS sotvsa_sot_math sotvsa_test_support)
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
