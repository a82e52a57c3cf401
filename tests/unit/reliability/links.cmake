# End-to-end runs through run_profile on tiny datasets written by the tests
# (the dataset tests' fixture), with the diverging estimator fixture found
# through a profile's plugin_dirs.
target_include_directories(test_${module} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/unit/dataset)
target_compile_definitions(test_${module} PRIVATE
  CRVIOS_TEST_BROKEN_PLUGIN_DIR="${CMAKE_BINARY_DIR}/tests/broken_plugins")
add_dependencies(test_${module} diverging)
# Estimator isolation: the worker the isolated runs start (found next to the test in bin/).
add_dependencies(test_${module} crvios-estimator-worker)
