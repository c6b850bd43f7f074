# Tests and benchmarks of the rigid-body dynamics math library (entities/dynamics/math).
foreach(t urdf configuration kinematics dynamics conservation hand_computed armature allocation)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_dynamics_${t}.cpp)
    sotvsa_add_test(test_dynamics_${t} SOURCES test_dynamics_${t}.cpp LIBS sotvsa_dynamics_math sotvsa_test_support)
  endif()
endforeach()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_dynamics.cpp)
  sotvsa_add_benchmark(bench_dynamics SOURCES bench_dynamics.cpp LIBS sotvsa_dynamics_math)
endif()
