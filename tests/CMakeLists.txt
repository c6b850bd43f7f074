# One folder of tests per module, mirroring the source tree.
foreach(module IN ITEMS kernel std plugins dynamics vsa tasks sot compliance simulation lcm scenarios)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
