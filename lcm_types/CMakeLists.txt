# The LCM message types of sot-vsa (package `sotvsa`).
#
# The .lcm files here are the only source: the build generates the C++ headers
# (lcm-gen -x) into the build tree, exposed by the INTERFACE target sotvsa_lcm_types, and
# a Java jar of the same types (lcm-gen -j + UseJava) that lcm-spy loads to decode the
# project's channels (scripts/lcm-spy). Generated code is never committed.
find_program(LCM_GEN lcm-gen)
if(NOT LCM_GEN)
  message(FATAL_ERROR "lcm-gen not found: install liblcm-bin (or configure with -DSOTVSA_WITH_LCM=OFF)")
endif()

set(SOTVSA_LCM_TYPES vector_t matrix_t joint_references_t joint_state_t robot_state_t graph_status_t)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)

set(lcm_files "")
set(cpp_headers "")
set(java_sources "")
foreach(type IN LISTS SOTVSA_LCM_TYPES)
  list(APPEND lcm_files ${CMAKE_CURRENT_SOURCE_DIR}/${type}.lcm)
  list(APPEND cpp_headers ${gen_dir}/cpp/sotvsa/${type}.hpp)
  list(APPEND java_sources ${gen_dir}/java/sotvsa/${type}.java)
endforeach()

add_custom_command(OUTPUT ${cpp_headers}
  COMMAND ${LCM_GEN} -x --cpp-hpath ${gen_dir}/cpp ${lcm_files}
  DEPENDS ${lcm_files}
  COMMENT "lcm-gen -x: C++ headers of the sotvsa LCM types")
add_custom_target(sotvsa_lcm_types_cpp DEPENDS ${cpp_headers})

add_library(sotvsa_lcm_types INTERFACE)
add_dependencies(sotvsa_lcm_types sotvsa_lcm_types_cpp)
# SYSTEM: generated code is not ours to keep warning-free.
target_include_directories(sotvsa_lcm_types SYSTEM INTERFACE ${gen_dir}/cpp)
set(SOTVSA_LCM_TYPE_NAMES ${SOTVSA_LCM_TYPES} PARENT_SCOPE)

# The Java jar for lcm-spy. Optional: without a JDK the plugin still builds.
find_package(Java COMPONENTS Development)
find_file(LCM_JAR lcm.jar PATHS /usr/share/java NO_DEFAULT_PATH)
if(Java_FOUND AND LCM_JAR)
  include(UseJava)
  add_custom_command(OUTPUT ${java_sources}
    COMMAND ${LCM_GEN} -j --jpath ${gen_dir}/java ${lcm_files}
    DEPENDS ${lcm_files}
    COMMENT "lcm-gen -j: Java classes of the sotvsa LCM types")
  add_jar(sotvsa_lcm_types_jar SOURCES ${java_sources} INCLUDE_JARS ${LCM_JAR}
    OUTPUT_NAME sotvsa_lcmtypes OUTPUT_DIR ${PROJECT_BINARY_DIR}/share/java)
  # Build the jar with `all`, so scripts/lcm-spy finds it after a plain build.
  set_target_properties(sotvsa_lcm_types_jar PROPERTIES EXCLUDE_FROM_ALL FALSE)
  set(SOTVSA_LCM_TYPES_JAR ${PROJECT_BINARY_DIR}/share/java/sotvsa_lcmtypes.jar CACHE INTERNAL "")
  install(FILES ${SOTVSA_LCM_TYPES_JAR} DESTINATION ${CMAKE_INSTALL_DATADIR}/java OPTIONAL)
else()
  message(STATUS "sotvsa: no JDK or no lcm.jar (liblcm-java): the LCM types jar for lcm-spy is not built")
endif()
