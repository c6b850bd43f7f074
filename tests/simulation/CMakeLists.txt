# Tests of the whole-body simulator (entities/simulation).
foreach(t contact free_fall standing friction allocation)
  sotvsa_add_test(test_simulation_${t} SOURCES test_simulation_${t}.cpp
    LIBS sotvsa_simulation_math sotvsa_dynamics_math sotvsa_test_support)
endforeach()
sotvsa_add_test(test_simulation_entity SOURCES test_simulation_entity.cpp
  LIBS sotvsa_kernel sotvsa_simulation_math sotvsa_dynamics_math sotvsa_test_support)
add_dependencies(test_simulation_entity sotvsa_plugin_simulation sotvsa_plugin_std)
sotvsa_add_benchmark(bench_simulation SOURCES bench_simulation.cpp LIBS sotvsa_simulation_math sotvsa_dynamics_math)

# The entity from the Lua shell, as the README shows it: loads, runs, reports.
if(TARGET sotvsa AND SOTVSA_BUILD_TESTS)
  add_test(NAME simulation.LuaShell.WholeBodySimulatorRunsFromTheShell
    COMMAND $<TARGET_FILE:sotvsa> -e [=[
load_plugin("simulation")
local robot = new("WholeBodySimulator", "robot", {drop_height = 0.01})
robot.urdf = "scripts/models/hrp2_vsa.urdf"
sink(robot.q)
run{seconds = 0.1}
assert(not robot.diverged(1000), "diverged")
local w = robot.foot_wrenches(1000)
assert(w[3] + w[9] > 0, "the feet should touch the ground after a 1 cm drop")
assert(robot:status() == "ok")
print("ok")
]=]
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(simulation.LuaShell.WholeBodySimulatorRunsFromTheShell PROPERTIES LABELS simulation)
endif()
