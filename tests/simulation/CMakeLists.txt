# Tests of the whole-body simulator (entities/simulation).
foreach(t contact free_fall standing friction allocation)
  sotvsa_add_test(test_simulation_${t} SOURCES test_simulation_${t}.cpp
    LIBS sotvsa_simulation_math sotvsa_dynamics_math sotvsa_test_support)
endforeach()
