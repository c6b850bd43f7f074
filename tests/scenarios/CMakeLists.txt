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
