# sotvsa_add_plugin(name SOURCES ... [LIBS ...])
#
# Builds a runtime plugin: a module `<name>.so` that load_plugin("<name>") finds on the
# plugin search path. Used inside this tree and, through find_package(sotvsa), by
# plugins outside it (see plugins/example/).
function(sotvsa_add_plugin name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  set(target sotvsa_plugin_${name})
  add_library(${target} MODULE ${A_SOURCES})
  target_link_libraries(${target} PRIVATE sotvsa::kernel ${A_LIBS})
  set_target_properties(${target} PROPERTIES PREFIX "" OUTPUT_NAME ${name}
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  if(COMMAND sotvsa_warnings)
    sotvsa_warnings(${target})
  endif()
  # Outside the tree: the kernel's Eigen-relevant flags (from sotvsaConfig.cmake).
  if(SOTVSA_KERNEL_FLAGS)
    target_compile_options(${target} PRIVATE ${SOTVSA_KERNEL_FLAGS})
    target_link_options(${target} PRIVATE ${SOTVSA_KERNEL_FLAGS})
  endif()
  if(DEFINED SOTVSA_PLUGIN_BUILD_DIR)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${SOTVSA_PLUGIN_BUILD_DIR})
  endif()
  if(DEFINED SOTVSA_PLUGIN_INSTALL_DIR AND PROJECT_NAME STREQUAL "sotvsa")
    install(TARGETS ${target} LIBRARY DESTINATION ${SOTVSA_PLUGIN_INSTALL_DIR})
    # plugins live in <libdir>/sotvsa/plugins; the libraries they link in <libdir>
    set_target_properties(${target} PROPERTIES INSTALL_RPATH "$ORIGIN/../..")
  endif()
endfunction()
