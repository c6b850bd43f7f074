# Helpers shared by the test programs of several modules.
add_library(sotvsa_test_support STATIC allocation_counter.cpp realtime_memory.cpp)
sotvsa_warnings(sotvsa_test_support)
target_include_directories(sotvsa_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# The counter counts: what every allocation test relies on, in plain and sanitized builds.
sotvsa_add_test(test_allocation_counter SOURCES test_allocation_counter.cpp LIBS sotvsa_test_support Eigen3::Eigen)

# What the test programs rely on from CTest (their own temporary directory).
sotvsa_add_test(test_environment SOURCES test_environment.cpp)
