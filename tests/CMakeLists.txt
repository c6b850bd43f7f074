# One folder of tests per module, mirroring the source tree.
# SOTVSA_SKIP_TEST_MODULES (a ;-list, e.g. "package;dynamics") leaves modules out of a
# build, for a quick local iteration; CI builds them all. A module whose entity families
# are not built (SOTVSA_ENTITY_FAMILIES) is left out too, and the configure log says so.
set(SOTVSA_SKIP_TEST_MODULES "" CACHE STRING "test modules not to build")

# The entity families each module's tests load or link (the others need none; lcm and
# regress check for their targets themselves).
set(_families_all std dynamics vsa tasks sot compliance simulation)
set(_needs_std std)
set(_needs_plugins std)
set(_needs_dynamics std dynamics)
set(_needs_vsa std dynamics vsa simulation)
set(_needs_tasks std dynamics tasks)
set(_needs_sot std dynamics sot)
set(_needs_compliance std dynamics vsa compliance)
set(_needs_simulation std dynamics simulation)
set(_needs_scenarios ${_families_all})
set(_needs_package ${_families_all})
set(_needs_fuzz dynamics)

add_subdirectory(support)
foreach(module IN ITEMS kernel shell package std plugins dynamics ocp vsa tasks sot compliance simulation lcm scenarios regress fuzz)
  if(module IN_LIST SOTVSA_SKIP_TEST_MODULES OR NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    continue()
  endif()
  set(_missing "")
  foreach(family IN LISTS _needs_${module})
    if(NOT family IN_LIST SOTVSA_ENTITY_FAMILIES)
      list(APPEND _missing ${family})
    endif()
  endforeach()
  if(_missing)
    message(STATUS "tests/${module} left out: it needs the entity families ${_missing} (SOTVSA_ENTITY_FAMILIES)")
    continue()
  endif()
  add_subdirectory(${module})
endforeach()
