# Install the project into a scratch prefix, build plugins/example against the installed
# package as an outside user would (with the compiler of this build: the package adds the
# kernel's sanitizer and -march flags itself), and load it from the installed shell.
add_test(NAME package.out_of_tree_plugin
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree_plugin.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
    ${CMAKE_CXX_COMPILER}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(package.out_of_tree_plugin PROPERTIES TIMEOUT 600 LABELS package)
