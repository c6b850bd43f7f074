# The Lua shell: libsotvsa_lua (the binding) and the `sotvsa` program.
find_library(READLINE_LIBRARY readline REQUIRED)

add_library(sotvsa_lua SHARED
  lua_values.cpp
  lua_help.cpp
  graph_script.cpp
  lua_api.cpp
  line_reader.cpp
  lua_shell.cpp)
add_library(sotvsa::lua ALIAS sotvsa_lua)
sotvsa_warnings(sotvsa_lua)
target_include_directories(sotvsa_lua PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>)
target_link_libraries(sotvsa_lua PUBLIC sotvsa_kernel PRIVATE PkgConfig::LUA ${READLINE_LIBRARY})
set_target_properties(sotvsa_lua PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})

add_executable(sotvsa main.cpp)
sotvsa_warnings(sotvsa)
target_link_libraries(sotvsa PRIVATE sotvsa_lua)
set_target_properties(sotvsa PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
