# The installed package works for outside authors: install, build the
# out-of-tree plugin in project/ with find_package(crvios), run the
# conformance suite on it.
add_test(NAME conformance.external_plugin
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
          -DGENERATOR=${CMAKE_GENERATOR} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_external.cmake)
set_tests_properties(conformance.external_plugin PROPERTIES LABELS "conformance;e2e" TIMEOUT 900)
crvios_test_cost(conformance.external_plugin)
