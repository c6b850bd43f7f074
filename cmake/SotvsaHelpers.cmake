# Small helpers shared by every part of the tree, so each CMakeLists reads as a list of
# what it builds.

# Warnings for the project's own code (not for third-party headers, which are SYSTEM).
function(sotvsa_warnings target)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor)
  else()  # clang has no -Wshadow=local
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wnon-virtual-dtor)
  endif()
  # g++ 12 reports false -Wrestrict warnings inside <string> for "literal" + std::string
  # (GCC bug 105651, fixed in 13); they are not about our code.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(SOTVSA_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
endfunction()

# sotvsa_add_library(name SOURCES ... [LIBS ...] [INCLUDE dir]) : a shared library of
# plain C++ (the math layer of a family, or the kernel).
# A family's math layer, sotvsa_<family>_math, is also exported: find_package(sotvsa)
# gives sotvsa::<family> (sotvsa::dynamics, sotvsa::vsa, ...) and installs its headers as
# <prefix>/include/sotvsa/<family>/math/*.hpp, included as <sotvsa/<family>/math/x.hpp>
# (or "<family>/math/x.hpp", as inside this tree).
function(sotvsa_add_library name)
  cmake_parse_arguments(A "" "INCLUDE" "SOURCES;LIBS" ${ARGN})
  add_library(${name} SHARED ${A_SOURCES})
  sotvsa_warnings(${name})
  if(A_INCLUDE)
    target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${A_INCLUDE}>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/sotvsa> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  endif()
  target_link_libraries(${name} PUBLIC ${A_LIBS})
  set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
  if(name MATCHES "^sotvsa_([a-z]+)_math$")
    set(family ${CMAKE_MATCH_1})
    set_target_properties(${name} PROPERTIES EXPORT_NAME ${family})
    add_library(sotvsa::${family} ALIAS ${name})
    install(TARGETS ${name} EXPORT sotvsaTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
    install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/math/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sotvsa/${family}/math
      FILES_MATCHING PATTERN "*.hpp")
  else()
    # Installed beside the kernel, so installed plugins that link it find it.
    install(TARGETS ${name} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  endif()
endfunction()

# sotvsa_add_program(name folder sources libs): what a test and a benchmark program share:
# its sources built with the warnings and linked with libs (each a list), told where the
# sources, the build and the plugins are (SOTVSA_SOURCE_DIR, SOTVSA_BINARY_DIR,
# SOTVSA_PLUGIN_BUILD_DIR), written to <build>/<folder>/.
function(sotvsa_add_program name folder sources libs)
  add_executable(${name} ${sources})
  sotvsa_warnings(${name})
  target_link_libraries(${name} PRIVATE ${libs})
  target_compile_definitions(${name} PRIVATE
    SOTVSA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SOTVSA_BINARY_DIR="${PROJECT_BINARY_DIR}"
    SOTVSA_PLUGIN_BUILD_DIR="${SOTVSA_PLUGIN_BUILD_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/${folder})
endfunction()

# sotvsa_add_test(name SOURCES ... [LIBS ...] [REALTIME]) : one GoogleTest program, registered
# with CTest test by test. Working directory is the source root so tests find
# ../shared and scripts/ the same way from any build dir. Each test's
# ::testing::TempDir() is the build's own test-tmp/ (TEST_TMPDIR), not the machine's
# /tmp: two builds (worktrees, a plain and a sanitizer build) testing at once on one
# machine wrote the same /tmp/wholebody_allocation_jump/ trace and one read the other's.
set(SOTVSA_TEST_TMPDIR ${PROJECT_BINARY_DIR}/test-tmp)
file(MAKE_DIRECTORY ${SOTVSA_TEST_TMPDIR})
function(sotvsa_add_test name)
  if(NOT SOTVSA_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(A "REALTIME" "" "SOURCES;LIBS;LABELS" ${ARGN})
  sotvsa_add_program(${name} tests "${A_SOURCES}" "${A_LIBS};GTest::gtest;GTest::gtest_main")
  # REALTIME: its tests pace runs and check what depends on being on time; each runs alone
  # (RUN_SERIAL): with another test at once (ctest -j) on 2 cores a paced run at normal
  # priority got 1 ms ticks, its groups overran and the balance it runs fell.
  set(lock "")
  if(A_REALTIME)
    set(lock RUN_SERIAL TRUE)
  endif()
  # Tests are named <module>.<Suite>.<Test> and labelled <module> (the folder under
  # tests/), so `ctest -R vsa` and `ctest -L vsa` both select a module.
  get_filename_component(module ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  include(GoogleTest)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} TEST_PREFIX "${module}."
    DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${module};${A_LABELS}" ENVIRONMENT "TEST_TMPDIR=${SOTVSA_TEST_TMPDIR}" ${lock})
endfunction()

# sotvsa_add_benchmark(name SOURCES ... [LIBS ...]) : one Google Benchmark program
# (not a test: speed is measured, not asserted).
function(sotvsa_add_benchmark name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS" ${ARGN})
  if(SOTVSA_BUILD_BENCHMARKS)
    sotvsa_add_program(${name} bench "${A_SOURCES}" "${A_LIBS};benchmark::benchmark;benchmark::benchmark_main")
  endif()
endfunction()
