# The child-process runner is internal to the suite (host/src/conformance).
target_include_directories(test_conformance PRIVATE ${PROJECT_SOURCE_DIR}/host/src/conformance)
target_compile_definitions(test_conformance PRIVATE
  CRVIOS_TEST_PLUGIN_DIR="${CRVIOS_PLUGIN_OUTPUT_DIR}"
  CRVIOS_TEST_BROKEN_PLUGIN_DIR="${CMAKE_BINARY_DIR}/tests/broken_plugins")
add_dependencies(test_conformance c_examples broken abi2_only)
