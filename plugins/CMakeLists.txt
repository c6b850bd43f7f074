# Plugins that connect the graph to the outside. plugins/example/ is not listed: it is a
# template for out-of-tree plugins and a test builds it against the installed package.
if(SOTVSA_WITH_LCM)
  add_subdirectory(${PROJECT_SOURCE_DIR}/lcm_types ${PROJECT_BINARY_DIR}/lcm_types)
  add_subdirectory(lcm)
endif()
