# Helpers shared by the test programs of several modules.
# sotvsa_test_headers: the header-only helpers (error messages), for a program that must not
# link the allocation counter (it replaces malloc); sotvsa_test_support: those and the counter.
add_library(sotvsa_test_headers INTERFACE)
target_include_directories(sotvsa_test_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
add_library(sotvsa_test_support STATIC allocation_counter.cpp realtime_memory.cpp)
sotvsa_warnings(sotvsa_test_support)
target_link_libraries(sotvsa_test_support PUBLIC sotvsa_test_headers)

# The counter counts: what every allocation test relies on, in plain and sanitized builds.
sotvsa_add_test(test_allocation_counter SOURCES test_allocation_counter.cpp LIBS sotvsa_test_support Eigen3::Eigen)

# What the test programs rely on from CTest (their own temporary directory).
sotvsa_add_test(test_environment SOURCES test_environment.cpp)
