# Tests and benchmark of the lcm plugin. They use memq:// and file:// only, except the
# two-process test and the lcm-spy check, which send multicast inside a private network
# namespace they create and delete (and skip where namespaces cannot be made).
if(NOT SOTVSA_WITH_LCM OR NOT TARGET sotvsa_lcm_core)
  return()
endif()

function(lcm_test name)
  sotvsa_add_test(${name} SOURCES ${name}.cpp LIBS sotvsa_lcm_core LABELS lcm)
  if(TARGET ${name})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    add_dependencies(${name} sotvsa_plugin_std)
  endif()
endfunction()

lcm_test(test_lcm_roundtrip)
lcm_test(test_lcm_publisher_rate)
lcm_test(test_lcm_subscriber_validation)
lcm_test(test_lcm_watchdog)
lcm_test(test_lcm_realtime)
