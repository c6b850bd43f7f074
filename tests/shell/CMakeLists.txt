# The Lua shell driven as a user drives it: through stdin, through a pseudo-terminal
# (completion), and by running the scenario scripts.
sotvsa_add_test(test_shell SOURCES test_shell.cpp LIBS util)
add_dependencies(test_shell sotvsa sotvsa_plugin_std)

add_test(NAME shell.demo_filter_script
  COMMAND $<TARGET_FILE:sotvsa> scripts/demo_filter.lua ${PROJECT_BINARY_DIR}/test-out
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# An output directory with a space, a quote and a '$' in its name: the scripts quote
# every path they hand to /bin/sh (scripts/os_util.lua), so the trace and the plot land
# in that directory (before, the unquoted path ran as several words).
add_test(NAME shell.scripts_quote_their_output_paths
  COMMAND sh -c [=[rm -rf "$1" && "$0" scripts/demo_filter.lua "$1" && test -s "$1/demo_filter.csv" && test -s "$1/demo_filter_plot.png" && test -s "$1/demo_filter.png"]=]
          $<TARGET_FILE:sotvsa> "${PROJECT_BINARY_DIR}/test out/it's $HOME"
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# ... and a relative one that starts with '-' (mkdir and dot would read it as an option).
# Run from the source tree (the scripts find their helpers there), so the directory is
# made there and removed after.
add_test(NAME shell.scripts_take_an_output_path_starting_with_a_dash
  COMMAND sh -c [=[rm -rf ./-test-out && "$0" scripts/demo_filter.lua -test-out && test -s ./-test-out/demo_filter.csv && test -s ./-test-out/demo_filter.png && test -s ./-test-out/demo_filter_plot.png; ok=$?; rm -rf ./-test-out; exit $ok]=]
          $<TARGET_FILE:sotvsa>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# os_util.plot returns whether the PNG was made, os_util.run how a command ended (an
# interrupted one is a failure): the scenario scripts check both.
add_test(NAME shell.os_util_reports_failed_commands_and_plots
  COMMAND $<TARGET_FILE:sotvsa> tests/shell/test_os_util.lua ${PROJECT_BINARY_DIR}/test-out/os_util
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# scripts/sequence.lua: a table of phases run by a Sequencer, at exact ticks, with clear errors.
add_test(NAME shell.sequence_runs_phases_at_exact_ticks
  COMMAND $<TARGET_FILE:sotvsa> tests/shell/test_sequence.lua
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# The Lua <-> Value conversion on a bare lua_State (the fuzz_lua_values findings).
sotvsa_add_test(test_lua_values SOURCES test_lua_values.cpp LIBS sotvsa_lua PkgConfig::LUA)
