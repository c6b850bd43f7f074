# Tests and benchmark of the lcm plugin. They use memq:// and file:// only, except the
# two-process test and the lcm-spy check, which send multicast inside a private network
# namespace they create and delete (and skip where namespaces cannot be made).
if(NOT SOTVSA_WITH_LCM OR NOT TARGET sotvsa_lcm_core)
  return()
endif()

function(lcm_test name)
  sotvsa_add_test(${name} SOURCES ${name}.cpp LIBS sotvsa_lcm_core LABELS lcm ${ARGN})
  if(TARGET ${name})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    add_dependencies(${name} sotvsa_plugin_std)
  endif()
endfunction()

lcm_test(test_lcm_roundtrip)
lcm_test(test_lcm_publisher_rate)
lcm_test(test_lcm_subscriber_validation)
lcm_test(test_lcm_watchdog)
lcm_test(test_lcm_robot_state)
lcm_test(test_lcm_realtime)
if(TARGET test_lcm_realtime)
  target_link_libraries(test_lcm_realtime PRIVATE sotvsa_test_support)
endif()

# The Lua helpers (scripts/lcm/lcm.lua) through the real shell and the real plugin.
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa)
  add_test(NAME lcm_lua_helpers COMMAND $<TARGET_FILE:sotvsa> tests/lcm/test_lcm_lua.lua
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(lcm_lua_helpers PROPERTIES LABELS lcm TIMEOUT 120)
  # The deployment's scripts build the joint stage (the vsa plugin): not in a build of the
  # threaded parts only (SOTVSA_ENTITY_FAMILIES=std, the TSan run), where it could only fail.
  if(TARGET sotvsa_plugin_vsa)
    add_test(NAME lcm_deployment_subscribers_have_bounds COMMAND $<TARGET_FILE:sotvsa> tests/lcm/test_lcm_deployment_bounds.lua
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(lcm_deployment_subscribers_have_bounds PROPERTIES LABELS lcm TIMEOUT 120)
  endif()
endif()

sotvsa_add_benchmark(bench_lcm SOURCES bench_lcm.cpp LIBS sotvsa_lcm_core)
if(TARGET bench_lcm)
  target_include_directories(bench_lcm PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(bench_lcm sotvsa_plugin_std)
endif()

# Multicast in a private network namespace: needs root, the shell and the vsa plugin.
lcm_test(test_lcm_two_process REALTIME)
if(TARGET test_lcm_two_process)
  add_dependencies(test_lcm_two_process sotvsa sotvsa_plugin_lcm)
  if(TARGET sotvsa_plugin_vsa)
    add_dependencies(test_lcm_two_process sotvsa_plugin_vsa)
  endif()
endif()

# lcm-spy through scripts/lcm-spy, in a namespace under Xvfb: it must find the project's
# 6 types and take the screenshots (skipped, code 77, without namespaces or X tools).
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa AND TARGET sotvsa_lcm_types_jar)
  add_test(NAME lcm_spy_decodes_the_project_channels
    COMMAND bash -c "out=$(mktemp -d) && SOTVSA=$<TARGET_FILE:sotvsa> BUILD_DIR=${PROJECT_BINARY_DIR} scripts/lcm/spy_screenshot.sh \"$out\"; rc=$?; [ $rc -eq 77 ] && exit 77; [ $rc -eq 0 ] && grep -q 'Found 6 LCM types' \"$out/lcm_spy.log\" && test -s \"$out/lcm_spy_joint_state.png\"; rc=$?; rm -rf \"$out\"; exit $rc"
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(lcm_spy_decodes_the_project_channels PROPERTIES LABELS lcm SKIP_RETURN_CODE 77 TIMEOUT 180)
endif()

# The balance controller as two processes (scripts/wholebody/two_process.sh): the robot
# (simulator + joint stage, 10 kHz) and the controller (whole-body and compliance stages,
# 1 kHz) over multicast inside a private network namespace it creates and deletes
# (skipped, code 77, where one cannot be made or SCHED_FIFO is refused), then the same
# balance in one process and the comparison within its stated tolerances
# (two_process.lua compare ... check).
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa AND TARGET sotvsa_plugin_vsa AND TARGET sotvsa_plugin_sot
   AND TARGET sotvsa_plugin_compliance AND TARGET sotvsa_plugin_simulation AND TARGET sotvsa_plugin_dynamics)
  add_test(NAME lcm_wholebody_two_process_matches_one_process
    COMMAND bash -c "out=$(mktemp -d) && SOTVSA=$<TARGET_FILE:sotvsa> scripts/wholebody/two_process.sh \"$out\" 1.0 compliance check; rc=$?; rm -rf \"$out\"; exit $rc"
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(lcm_wholebody_two_process_matches_one_process PROPERTIES LABELS "lcm;scenarios"
    SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE)
endif()
