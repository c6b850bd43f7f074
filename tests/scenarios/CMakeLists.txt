# Scenario-level tests: graphs of plugin entities against the math they wrap, and the
# real-time property of whole joint-stage graphs.
sotvsa_add_test(test_joint_stage_graph SOURCES test_joint_stage_graph.cpp LIBS sotvsa_kernel sotvsa_vsa_math)
add_dependencies(test_joint_stage_graph sotvsa_plugin_std sotvsa_plugin_vsa)
sotvsa_add_test(test_joint_stage_allocation SOURCES test_joint_stage_allocation.cpp joint_stage_bank.cpp
  LIBS sotvsa_kernel sotvsa_test_support)
add_dependencies(test_joint_stage_allocation sotvsa_plugin_std sotvsa_plugin_vsa)
sotvsa_add_benchmark(bench_joint_stage SOURCES bench_joint_stage.cpp joint_stage_bank.cpp LIBS sotvsa_kernel sotvsa_vsa_math)
if(TARGET bench_joint_stage)
  add_dependencies(bench_joint_stage sotvsa_plugin_std sotvsa_plugin_vsa)
endif()


sotvsa_add_test(test_robot_dynamics_entity SOURCES test_robot_dynamics_entity.cpp LIBS sotvsa_kernel sotvsa_dynamics_math)
add_dependencies(test_robot_dynamics_entity sotvsa_plugin_dynamics)

# The README's main job itself (scripts/bootstrap.sh demo runs it).
add_test(NAME scenarios.main_job
  COMMAND $<TARGET_FILE:sotvsa> scripts/main.lua ${PROJECT_BINARY_DIR}/test-out-main
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# The whole two-stage controller as balance.lua builds it, stepped under the allocation
# counter (needs the shell library and every plugin the script loads).
if(TARGET sotvsa_lua AND TARGET sotvsa_plugin_sot AND TARGET sotvsa_plugin_compliance
   AND TARGET sotvsa_plugin_simulation AND TARGET sotvsa_plugin_vsa AND TARGET sotvsa_plugin_dynamics)
  sotvsa_add_test(test_wholebody_allocation SOURCES test_wholebody_allocation.cpp
    LIBS sotvsa_lua sotvsa_test_support)
  if(TARGET test_wholebody_allocation)
    add_dependencies(test_wholebody_allocation sotvsa_plugin_std sotvsa_plugin_simulation sotvsa_plugin_dynamics
      sotvsa_plugin_sot sotvsa_plugin_compliance sotvsa_plugin_vsa)
  endif()
  # The same controller paced in real time: no page fault, no allocation in its steady state.
  sotvsa_add_test(test_wholebody_paced_faults SOURCES test_wholebody_paced_faults.cpp
    LIBS sotvsa_lua sotvsa_test_support REALTIME)
  if(TARGET test_wholebody_paced_faults)
    add_dependencies(test_wholebody_paced_faults sotvsa_plugin_std sotvsa_plugin_simulation sotvsa_plugin_dynamics
      sotvsa_plugin_sot sotvsa_plugin_compliance sotvsa_plugin_vsa)
  endif()
endif()

# The soak (scripts/wholebody/soak.lua): balance with its compliance stage for one simulated
# minute, VmRSS sampled every 10 s, which must not grow more than 4 MB after the first sample
# (~1.5 min here). The hour: sotvsa scripts/wholebody/soak.lua out 60 (docs/regression.md).
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa AND TARGET sotvsa_plugin_sot AND TARGET sotvsa_plugin_vsa
   AND TARGET sotvsa_plugin_simulation AND TARGET sotvsa_plugin_compliance AND TARGET sotvsa_plugin_dynamics)
  add_test(NAME scenarios.SoakBalanceOneMinuteHoldsItsMemoryFlat
    COMMAND $<TARGET_FILE:sotvsa> scripts/wholebody/soak.lua ${PROJECT_BINARY_DIR}/test-out-soak 1 10 4
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(scenarios.SoakBalanceOneMinuteHoldsItsMemoryFlat PROPERTIES LABELS soak TIMEOUT 600)
  # Under ASan, a freed block waits in the allocator's quarantine (256 MB by default)
  # before it is reused, so what Lua allocates and frees between the runs takes fresh
  # pages each period and VmRSS grows with the quarantine, not with the run: +6.9 MB over
  # this test's minute, 1.2 MB a period; +1.1 MB with the quarantine off, +0.7 MB in a
  # plain build (measured: docs/regression.md, Sanitizers). With the quarantine off, ASan reuses freed memory as
  # malloc does, so the same 4 MB bound applies and still catches a growth; every other
  # test keeps the quarantine for use after free. Appended, so it wins over the caller's
  # ASAN_OPTIONS (detect_leaks and the rest are kept). A sanitizer also runs the minute
  # 10 to 20 times slower (3 ms per tick on a loaded machine, 0.15 ms plain): 3600 s.
  if(SOTVSA_SANITIZE MATCHES "address")
    set_tests_properties(scenarios.SoakBalanceOneMinuteHoldsItsMemoryFlat PROPERTIES
      ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=string_append::quarantine_size_mb=0")
  endif()
  if(NOT SOTVSA_SANITIZE STREQUAL "")
    set_tests_properties(scenarios.SoakBalanceOneMinuteHoldsItsMemoryFlat PROPERTIES TIMEOUT 3600)
  endif()
endif()

# scenario_test(name labels timeout command...): a test running `command` from the source
# root.
function(scenario_test name labels timeout)
  add_test(NAME ${name} COMMAND ${ARGN} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES LABELS "${labels}" TIMEOUT ${timeout})
endfunction()

# The landing's torque bound (jump.lua landing_torque=1): the springs' deflection limits,
# the deflection carrying a torque against the actuators' inverse maps, where the linear
# bound K >= |tau| / delta_max holds, the prediction (tests/scenarios/test_jump_landing_torque.lua).
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa)
  scenario_test(scenarios.JumpLandingTorqueBoundMeetsTheSpringMaps scenarios 60
    $<TARGET_FILE:sotvsa> tests/scenarios/test_jump_landing_torque.lua)
endif()

# The jump's take-off (jump.lua's default: the unload, the soles' force bound ramped to 0,
# the blended release) against the old switch, on ideal torque sources: the torque
# reference's largest 1 ms change, the ramp against its closed form, the ground forces in
# their cones (tests/scenarios/test_jump_takeoff.lua; two jumps, ~30 s).
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa AND TARGET sotvsa_plugin_sot AND TARGET sotvsa_plugin_vsa
   AND TARGET sotvsa_plugin_simulation AND TARGET sotvsa_plugin_compliance AND TARGET sotvsa_plugin_dynamics)
  scenario_test(scenarios.JumpTakesOffWithoutATorqueStep scenarios 600
    $<TARGET_FILE:sotvsa> tests/scenarios/test_jump_takeoff.lua $<TARGET_FILE:sotvsa> ${PROJECT_BINARY_DIR}/test-out-takeoff)
endif()

# The jump's landing on the VSAs with the compliance stage (jump.lua's default: the stance
# torque blended in from the flight's over 5 ms) against the stance torque at once: the
# reference's largest 1 ms change, the impact figures of both legs within the paper's, Newton
# on the simulator's ground force, the cones, K* at the touchdown
# (tests/scenarios/test_jump_landing.lua; two jumps, ~30 s).
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa AND TARGET sotvsa_plugin_sot AND TARGET sotvsa_plugin_vsa
   AND TARGET sotvsa_plugin_simulation AND TARGET sotvsa_plugin_compliance AND TARGET sotvsa_plugin_dynamics)
  scenario_test(scenarios.JumpLandsWithoutATorqueSpike scenarios 600
    $<TARGET_FILE:sotvsa> tests/scenarios/test_jump_landing.lua $<TARGET_FILE:sotvsa> ${PROJECT_BINARY_DIR}/test-out-landing)
endif()

# The balance controller with its rate groups (hrp2.rate_groups, docs/realtime.md): the
# same 1 kHz trace inline, threaded and paced (1 s simulated; the paced comparison only
# when that run had no overrun).
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa AND TARGET sotvsa_plugin_sot AND TARGET sotvsa_plugin_vsa
   AND TARGET sotvsa_plugin_simulation AND TARGET sotvsa_plugin_compliance AND TARGET sotvsa_plugin_dynamics)
  add_test(NAME scenarios.LiveBalanceIsTheSameInlineThreadedAndPaced
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/live_identical.sh $<TARGET_FILE:sotvsa> ${PROJECT_BINARY_DIR}/test-out-live 1
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(scenarios.LiveBalanceIsTheSameInlineThreadedAndPaced PROPERTIES LABELS "scenarios;realtime"
    TIMEOUT 600 RUN_SERIAL TRUE)
  add_test(NAME scenarios.LiveJumpIsTheSameFastAndPaced
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/jump_live_identical.sh $<TARGET_FILE:sotvsa> ${PROJECT_BINARY_DIR}/test-out-live-jump
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(scenarios.LiveJumpIsTheSameFastAndPaced PROPERTIES LABELS "scenarios;realtime" TIMEOUT 600
    RUN_SERIAL TRUE)
endif()

# The replay benchmarks (replay_bench.hpp): a run recorded through the shell, its 10 kHz
# group replayed alone. bench_jump_fast_tick: the jump's joint stage, with and without the
# bank's pass cap. bench_balance_base_tick: the live balance controller's base group, the
# metrics as one TorqueMetricsBank or as the 30 TorqueMetrics and 60 Selections it replaced.
if(TARGET sotvsa_lua AND TARGET sotvsa_plugin_sot AND TARGET sotvsa_plugin_vsa)
  foreach(bench bench_jump_fast_tick bench_balance_base_tick)
    sotvsa_add_benchmark(${bench} SOURCES ${bench}.cpp LIBS sotvsa_lua sotvsa_kernel)
    if(TARGET ${bench})
      add_dependencies(${bench} sotvsa_plugin_std sotvsa_plugin_simulation sotvsa_plugin_dynamics
        sotvsa_plugin_sot sotvsa_plugin_compliance sotvsa_plugin_vsa)
    endif()
  endforeach()
endif()

# balance.lua's default stage (stage=best) holds the issue's 80 N push that the old default
# (stage=equality) tips under, judged on the simulator's contact data
# (tests/scenarios/test_balance_default_push.lua; two balance runs, ~1-2 min).
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa AND TARGET sotvsa_plugin_sot AND TARGET sotvsa_plugin_vsa
   AND TARGET sotvsa_plugin_simulation AND TARGET sotvsa_plugin_dynamics)
  scenario_test(scenarios.BalanceDefaultHoldsThePushTheOldDefaultTipsUnder scenarios 900
    $<TARGET_FILE:sotvsa> tests/scenarios/test_balance_default_push.lua $<TARGET_FILE:sotvsa>
    ${PROJECT_BINARY_DIR}/test-out-balance-default)
endif()

# The capture-point law's box inside the CoP the constrained stage's cones reach
# (capture.cop_reach against an enumeration of the soles' corner forces), and the 150 N
# push of balance_capture_point with and without it: the angular momentum's level exact,
# no torque step beyond a knee's from rest, every corner down (docs/hqp.md sec. 6.19;
# tests/scenarios/test_capture_point_reach.lua; two balance runs, ~10-30 s).
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa AND TARGET sotvsa_plugin_sot AND TARGET sotvsa_plugin_vsa
   AND TARGET sotvsa_plugin_simulation AND TARGET sotvsa_plugin_dynamics)
  scenario_test(scenarios.CapturePointBoxInsideTheReachHasNoPulse scenarios 600
    $<TARGET_FILE:sotvsa> tests/scenarios/test_capture_point_reach.lua $<TARGET_FILE:sotvsa>
    ${PROJECT_BINARY_DIR}/test-out-capture-point-reach)
endif()
