# Tests of the whole-body simulator (entities/simulation).
foreach(t contact free_fall standing friction allocation)
  sotvsa_add_test(test_simulation_${t} SOURCES test_simulation_${t}.cpp
    LIBS sotvsa_simulation_math sotvsa_dynamics_math sotvsa_test_support)
endforeach()
sotvsa_add_test(test_simulation_entity SOURCES test_simulation_entity.cpp
  LIBS sotvsa_kernel sotvsa_simulation_math sotvsa_dynamics_math sotvsa_test_support)
add_dependencies(test_simulation_entity sotvsa_plugin_simulation sotvsa_plugin_std)
sotvsa_add_benchmark(bench_simulation SOURCES bench_simulation.cpp LIBS sotvsa_simulation_math sotvsa_dynamics_math)
