# Tests of the vsa math layer: models, plant, DDP, MPC, closed-loop scenarios.
# Run them with: ctest --test-dir <build> -L vsa  (GoogleTest names carry no "vsa").
sotvsa_add_test(test_vsa_models SOURCES test_vsa_models.cpp LIBS sotvsa_vsa_math LABELS vsa)
sotvsa_add_test(test_vsa_ddp SOURCES test_vsa_ddp.cpp LIBS sotvsa_vsa_math LABELS vsa)
sotvsa_add_benchmark(bench_vsa SOURCES bench_vsa.cpp LIBS sotvsa_vsa_math)
sotvsa_add_test(test_vsa_scenarios SOURCES test_vsa_scenarios.cpp LIBS sotvsa_vsa_math LABELS vsa)
sotvsa_add_test(test_vsa_stability SOURCES test_vsa_stability.cpp LIBS sotvsa_vsa_math LABELS vsa)
sotvsa_add_test(test_vsa_realtime SOURCES test_vsa_realtime.cpp LIBS sotvsa_vsa_math sotvsa_test_support LABELS vsa)
sotvsa_add_test(test_vsa_mpc SOURCES test_vsa_mpc.cpp LIBS sotvsa_vsa_math LABELS vsa)
sotvsa_add_test(test_vsa_braking_barrier SOURCES test_vsa_braking_barrier.cpp LIBS sotvsa_vsa_math LABELS vsa)
sotvsa_add_test(test_vsa_disturbance_observer SOURCES test_vsa_disturbance_observer.cpp LIBS sotvsa_vsa_math LABELS vsa)
sotvsa_add_test(test_vsa_mpc_lanes SOURCES test_vsa_mpc_lanes.cpp LIBS sotvsa_vsa_math LABELS vsa)
if(SOTVSA_BUILD_TESTS)
  find_program(SOTVSA_NM nm)
  find_program(SOTVSA_OBJDUMP objdump)
  if(SOTVSA_NM AND SOTVSA_OBJDUMP)
    add_test(NAME vsa.LaneKernel.Avx2ObjectSharesNoAvx2Code
      COMMAND ${CMAKE_COMMAND} -DOBJECT=$<TARGET_OBJECTS:sotvsa_vsa_lane_kernel_avx2> -DNM=${SOTVSA_NM}
              -DOBJDUMP=${SOTVSA_OBJDUMP} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_lane_kernel_symbols.cmake)
    set_tests_properties(vsa.LaneKernel.Avx2ObjectSharesNoAvx2Code PROPERTIES LABELS vsa)
  endif()
endif()
# The torque range a VSA reaches within a horizon at its motor limits, against an
# enumeration of motor commands through ActuatorArray and the SEA's closed forms.
sotvsa_add_test(test_reachable_torque SOURCES test_reachable_torque.cpp LIBS sotvsa_vsa_math LABELS vsa)
sotvsa_add_test(test_vsa_plant SOURCES test_vsa_plant.cpp LIBS sotvsa_vsa_math LABELS vsa)
sotvsa_add_test(test_vsa_actuator_array SOURCES test_vsa_actuator_array.cpp LIBS sotvsa_kernel sotvsa_vsa_math sotvsa_simulation_math sotvsa_dynamics_math sotvsa_test_support LABELS vsa)
if(TARGET test_vsa_actuator_array)
  add_dependencies(test_vsa_actuator_array sotvsa_plugin_std sotvsa_plugin_simulation sotvsa_plugin_vsa)
endif()
sotvsa_add_test(test_vsa_mpc_bank_entity SOURCES test_vsa_mpc_bank_entity.cpp LIBS sotvsa_kernel sotvsa_vsa_math sotvsa_test_support LABELS vsa)
if(TARGET test_vsa_mpc_bank_entity)
  add_dependencies(test_vsa_mpc_bank_entity sotvsa_plugin_std sotvsa_plugin_vsa)
endif()
# The humanoid standing on 30 VSAs, assembled through the shell (scripts/wholebody/).
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa)
  add_test(NAME vsa.LuaShell.HumanoidStandsOnVsas
    COMMAND $<TARGET_FILE:sotvsa> scripts/wholebody/stand_vsa.lua ${PROJECT_BINARY_DIR}/test-out-stand 0.2
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(vsa.LuaShell.HumanoidStandsOnVsas PROPERTIES LABELS vsa TIMEOUT 300)
endif()
# TorqueMetrics' bounded record (vsa/math/tracking_record) against every sample kept (one
# channel, and N against N one-channel records and exhaustive small runs), and the
# TorqueMetrics and TorqueMetricsBank entities' answers and steady tick (no allocation, no
# page fault).
sotvsa_add_test(test_tracking_record SOURCES test_tracking_record.cpp LIBS sotvsa_vsa_math LABELS vsa)
sotvsa_add_test(test_torque_metrics_entity SOURCES test_torque_metrics_entity.cpp
  LIBS sotvsa_kernel sotvsa_vsa_math sotvsa_test_support LABELS vsa)
if(TARGET test_torque_metrics_entity)
  add_dependencies(test_torque_metrics_entity sotvsa_plugin_std sotvsa_plugin_vsa)
endif()
sotvsa_add_test(test_vsa_observer_entities SOURCES test_vsa_observer_entities.cpp LIBS sotvsa_kernel sotvsa_vsa_math LABELS vsa)
if(TARGET test_vsa_observer_entities)
  add_dependencies(test_vsa_observer_entities sotvsa_plugin_std sotvsa_plugin_vsa)
endif()
# scripts/wholebody/hrp2.lua's actuator tables: the stiffness range against the C++ models,
# the stiffness lead against hand-computed travel / rate (tests/vsa/test_hrp2_actuators.lua).
if(SOTVSA_BUILD_TESTS AND TARGET sotvsa)
  add_test(NAME vsa.LuaShell.Hrp2ActuatorRangesAndLeadsAreTheModels
    COMMAND $<TARGET_FILE:sotvsa> tests/vsa/test_hrp2_actuators.lua
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(vsa.LuaShell.Hrp2ActuatorRangesAndLeadsAreTheModels PROPERTIES LABELS vsa TIMEOUT 120)
endif()
