# Where the test plugins land (tests/plugins/CMakeLists.txt); the tests load
# them, so they must be built first.
target_compile_definitions(test_plugin_host PRIVATE
  CRVIOS_TEST_PLUGIN_DIR="${CRVIOS_PLUGIN_OUTPUT_DIR}"
  CRVIOS_TEST_BROKEN_PLUGIN_DIR="${CMAKE_BINARY_DIR}/tests/broken_plugins")
add_dependencies(test_plugin_host c_examples broken abi2_only)
