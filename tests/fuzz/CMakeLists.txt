# libFuzzer targets (SOTVSA_FUZZ=ON, clang): the inputs sot-vsa takes from outside.
#   fuzz_lcm_messages  bytes on an LCM channel: wire checks, lcm-gen decoders, subscribers
#   fuzz_urdf          a URDF document: the loader (urdfdom, then our checks and tree walk)
#   fuzz_lua_values    Lua values given to the shell: conversion to kernel Values and back
# Each has a seed corpus in corpus/<name>/; `scripts/bootstrap.sh fuzz [seconds]` builds
# them and runs each for that long (run.sh). The input of a crash found goes into the
# corpus too, with its fix: the normal suite replays every committed input through the
# target's checks (fuzz.<Suite>.* in each test program fuzz_<name>_replay).
add_custom_target(sotvsa_fuzz_targets)
set(SOTVSA_FUZZ_OUTPUT_DIR ${PROJECT_BINARY_DIR}/fuzz)

function(sotvsa_add_fuzzer name)
  cmake_parse_arguments(A "" "SUITE" "SOURCES;LIBS" ${ARGN})
  if(SOTVSA_FUZZ)
    add_executable(${name} ${A_SOURCES})
    sotvsa_warnings(${name})
    target_link_libraries(${name} PRIVATE ${A_LIBS})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${SOTVSA_FUZZ_OUTPUT_DIR})
    add_dependencies(sotvsa_fuzz_targets ${name})
  endif()
  sotvsa_add_test(${name}_replay SOURCES replay_test.cpp ${A_SOURCES} LIBS ${A_LIBS})
  if(TARGET ${name}_replay)
    target_compile_definitions(${name}_replay PRIVATE FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}"
      FUZZ_REPLAY_SUITE=${A_SUITE})
  endif()
endfunction()

if(SOTVSA_WITH_LCM AND TARGET sotvsa_lcm_core)
  sotvsa_add_fuzzer(fuzz_lcm_messages SUITE LcmMessages SOURCES fuzz_lcm_messages.cpp LIBS sotvsa_lcm_core)
  # Writes the seed corpus (valid and broken messages of each type); not a fuzzer.
  if(SOTVSA_FUZZ)
    add_executable(make_lcm_seeds make_lcm_seeds.cpp)
    target_link_libraries(make_lcm_seeds PRIVATE sotvsa_lcm_types)
    set_target_properties(make_lcm_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${SOTVSA_FUZZ_OUTPUT_DIR})
  endif()
endif()
if(TARGET sotvsa_dynamics_math)
  sotvsa_add_fuzzer(fuzz_urdf SUITE Urdf SOURCES fuzz_urdf.cpp LIBS sotvsa_dynamics_math)
  foreach(t fuzz_urdf fuzz_urdf_replay)
    if(TARGET ${t})
      target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/entities)
    endif()
  endforeach()
endif()
sotvsa_add_fuzzer(fuzz_lua_values SUITE LuaValues SOURCES fuzz_lua_values.cpp LIBS sotvsa_lua PkgConfig::LUA)
