# The lcm plugin: the only part of sot-vsa that links LCM (publish, subscribe, log,
# replay). Built when SOTVSA_WITH_LCM is on (plugins/CMakeLists.txt).
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)

# The entity code as a static library, so the tests and the benchmark can link the same
# objects the plugin is made of.
add_library(sotvsa_lcm_core STATIC
  lcm_bus.cpp
  wire.cpp
  streams.cpp
  stream_entity.cpp
  subscriber.cpp
  publisher.cpp
  logger.cpp
  subscribers.cpp
  log_player.cpp)
sotvsa_warnings(sotvsa_lcm_core)
set_target_properties(sotvsa_lcm_core PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(sotvsa_lcm_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sotvsa_lcm_core PUBLIC sotvsa::kernel sotvsa_lcm_types PkgConfig::LCM)
# Under TSan, GLib's locks annotated (see the file): compiled into each program and plugin
# that links liblcm, so that liblcm's calls find these definitions first.
if(SOTVSA_SANITIZE STREQUAL "thread")
  target_sources(sotvsa_lcm_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/tsan_glib_locks.cpp)
  target_link_libraries(sotvsa_lcm_core INTERFACE ${CMAKE_DL_LIBS})
endif()

sotvsa_add_plugin(lcm SOURCES plugin.cpp LIBS sotvsa_lcm_core)
