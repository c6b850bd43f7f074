# Install rules and the exported CMake package, so a plugin outside this tree can do
#   find_package(sotvsa REQUIRED)
#   sotvsa_add_plugin(myplugin SOURCES my.cpp)
# (see plugins/example/).
include(CMakePackageConfigHelpers)

set(SOTVSA_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/sotvsa)

install(TARGETS sotvsa_kernel EXPORT sotvsaTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS sotvsa_lua LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS sotvsa RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY kernel/include/sotvsa DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/include/sotvsa/kernel/version.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sotvsa/kernel)

install(EXPORT sotvsaTargets NAMESPACE sotvsa:: DESTINATION ${SOTVSA_CMAKE_INSTALL_DIR})
# What plugins built against the installed package must share with the kernel.
set(SOTVSA_KERNEL_FLAGS ${SOTVSA_SANITIZE_FLAGS})
if(SOTVSA_NATIVE)
  list(APPEND SOTVSA_KERNEL_FLAGS -march=native)
endif()
configure_package_config_file(cmake/sotvsaConfig.cmake.in
  ${PROJECT_BINARY_DIR}/sotvsaConfig.cmake
  INSTALL_DESTINATION ${SOTVSA_CMAKE_INSTALL_DIR}
  PATH_VARS SOTVSA_PLUGIN_INSTALL_DIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/sotvsaConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${PROJECT_BINARY_DIR}/sotvsaConfig.cmake
  ${PROJECT_BINARY_DIR}/sotvsaConfigVersion.cmake
  cmake/SotvsaPlugin.cmake
  DESTINATION ${SOTVSA_CMAKE_INSTALL_DIR})
