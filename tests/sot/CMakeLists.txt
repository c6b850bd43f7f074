# Tests of the sot family: the math layer on random systems (docs/wholebody.md sec. 10)
# and on the HRP-2-sized model, and the SotTorqueSolver entity in a graph.
foreach(t contact_dynamics hierarchy task_reference)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_sot_${t}.cpp)
    sotvsa_add_test(test_sot_${t} SOURCES test_sot_${t}.cpp LIBS sotvsa_sot_math)
  endif()
endforeach()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_sot_allocation.cpp)
  sotvsa_add_test(test_sot_allocation SOURCES test_sot_allocation.cpp LIBS sotvsa_sot_math sotvsa_dynamics_math
    sotvsa_test_support)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_sot_hrp2.cpp)
  sotvsa_add_test(test_sot_hrp2 SOURCES test_sot_hrp2.cpp LIBS sotvsa_sot_math sotvsa_dynamics_math)
endif()
