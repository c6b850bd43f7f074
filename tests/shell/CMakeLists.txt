# The Lua shell driven as a user drives it: through stdin, through a pseudo-terminal
# (completion), and by running the scenario scripts.
sotvsa_add_test(test_shell SOURCES test_shell.cpp LIBS util)
add_dependencies(test_shell sotvsa sotvsa_plugin_std)

add_test(NAME shell.demo_filter_script
  COMMAND $<TARGET_FILE:sotvsa> scripts/demo_filter.lua ${PROJECT_BINARY_DIR}/test-out
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
