# The regression runs (scripts/regress/run.lua): one ctest per scenario of
# scripts/regress/scenarios.lua, labelled `regress`, each running the scenario's script
# and comparing its figures and traces with tests/regress/golden/<name>/. Also: the
# comparisons themselves on known cases, the determinism the goldens rely on, and
# docs/results.md being the goldens' figures.
if(NOT (SOTVSA_BUILD_TESTS AND TARGET sotvsa))
  return()
endif()

add_test(NAME regress.compare_on_known_cases
  COMMAND $<TARGET_FILE:sotvsa> tests/regress/test_compare.lua ${CMAKE_CURRENT_BINARY_DIR}/compare
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(regress.compare_on_known_cases PROPERTIES LABELS regress TIMEOUT 60)

# The scenario names, read from the file that declares them (one source).
file(STRINGS ${PROJECT_SOURCE_DIR}/scripts/regress/scenarios.lua _lines REGEX "^  [a-z_]*[{(]?{?name = \"")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/regress/scenarios.lua)
set(_names "")
foreach(line IN LISTS _lines)
  string(REGEX MATCH "name = \"([A-Za-z0-9_]+)\"" _ "${line}")
  set(name ${CMAKE_MATCH_1})
  list(APPEND _names ${name})
  add_test(NAME regress.${name}
    COMMAND $<TARGET_FILE:sotvsa> scripts/regress/run.lua --quiet --out ${CMAKE_CURRENT_BINARY_DIR}/out/${name} ${name}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(regress.${name} PROPERTIES LABELS regress TIMEOUT 600)
endforeach()

add_test(NAME regress.every_fast_scenario_has_a_ctest
  COMMAND $<TARGET_FILE:sotvsa> tests/regress/check_ctests.lua ${_names}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(regress.every_fast_scenario_has_a_ctest PROPERTIES LABELS regress TIMEOUT 60)

# Same binary, same inputs: the same bits (what lets a golden be exact on its machine).
add_test(NAME regress.runs_are_deterministic
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deterministic.sh $<TARGET_FILE:sotvsa> ${CMAKE_CURRENT_BINARY_DIR}/deterministic
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(regress.runs_are_deterministic PROPERTIES LABELS regress TIMEOUT 600)

# docs/results.md is rendered from the goldens' figures (scripts/regress/results.lua).
add_test(NAME regress.results_page_shows_the_goldens
  COMMAND $<TARGET_FILE:sotvsa> scripts/regress/results.lua --check
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(regress.results_page_shows_the_goldens PROPERTIES LABELS regress TIMEOUT 60)

# The runner itself, end to end: a golden moved by 20 % fails, named in the table, with
# the report's overlay; the intact golden passes.
add_test(NAME regress.runner_fails_on_a_moved_golden
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/moved_golden.sh $<TARGET_FILE:sotvsa> ${CMAKE_CURRENT_BINARY_DIR}/moved_golden
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(regress.runner_fails_on_a_moved_golden PROPERTIES LABELS regress TIMEOUT 120)
