# Tests and benchmarks of the graph kernel (libsotvsa_kernel) and the std plugin.
#
# Each program covers one topic of DESIGN.md's "Kernel semantics". Programs that load the
# std plugin depend on it so that `ctest` after a partial build still finds std.so.

# Test plugins for the loader: built into a test folder, never into the real plugin folder
# and never installed (plain MODULE libraries, not sotvsa_add_plugin, which installs).
set(KT_PLUGIN_DIR ${CMAKE_BINARY_DIR}/tests/kernel_plugins)
function(kt_test_module name source)
  add_library(${name} MODULE ${source})
  target_link_libraries(${name} PRIVATE sotvsa_kernel)
  set_target_properties(${name} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${KT_PLUGIN_DIR}
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  sotvsa_warnings(${name})
endfunction()
kt_test_module(kt_good plugins/kt_good.cpp)
kt_test_module(kt_badabi plugins/kt_badabi.cpp)
# Built against a kernel ABI that does not exist: the loader must refuse it, naming both.
target_compile_definitions(kt_badabi PRIVATE SOTVSA_KERNEL_ABI=999)
kt_test_module(kt_notplugin plugins/kt_notplugin.cpp)
# Built with an Eigen heap alignment no default has (16, 32 or 64 B): the loader must
# refuse it, naming both configurations.
kt_test_module(kt_eigen_align plugins/kt_eigen_align.cpp)
target_compile_definitions(kt_eigen_align PRIVATE EIGEN_MAX_ALIGN_BYTES=128)

# kt_test(name source [std]) : one test program; `std` when it loads the std plugin.
function(kt_test name source)
  sotvsa_add_test(${name} SOURCES ${source} LIBS sotvsa_kernel sotvsa_test_support GTest::gmock LABELS kernel)
  if(TARGET ${name})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${name} PRIVATE KT_PLUGIN_DIR="${KT_PLUGIN_DIR}")
    if(ARGN)
      add_dependencies(${name} sotvsa_plugin_std)
    endif()
  endif()
endfunction()

kt_test(test_kernel_signals test_kernel_signals.cpp)
kt_test(test_kernel_plan test_kernel_plan.cpp)
kt_test(test_kernel_dependencies test_kernel_dependencies.cpp)
kt_test(test_kernel_rates test_kernel_rates.cpp)
kt_test(test_kernel_groups test_kernel_groups.cpp)
kt_test(test_kernel_wiring test_kernel_wiring.cpp)
kt_test(test_kernel_state test_kernel_state.cpp std)
kt_test(test_kernel_entities test_kernel_entities.cpp std)
kt_test(test_kernel_helpers test_kernel_helpers.cpp std)
kt_test(test_kernel_plugins test_kernel_plugins.cpp std)
kt_test(test_kernel_tracer test_kernel_tracer.cpp)
kt_test(test_kernel_scheduler test_kernel_scheduler.cpp)
kt_test(test_kernel_alloc test_kernel_alloc.cpp std)
kt_test(test_work_share test_work_share.cpp)
kt_test(test_std_sequencer test_std_sequencer.cpp std)
if(TARGET test_kernel_plugins)
  add_dependencies(test_kernel_plugins kt_good kt_badabi kt_notplugin kt_eigen_align)
endif()

# headers only (sotvsa_test_headers): the allocation counter stays out of the benchmark
sotvsa_add_benchmark(bench_kernel SOURCES bench_kernel.cpp LIBS sotvsa_kernel sotvsa_test_headers)
if(TARGET bench_kernel)
  target_include_directories(bench_kernel PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(bench_kernel sotvsa_plugin_std)
endif()
