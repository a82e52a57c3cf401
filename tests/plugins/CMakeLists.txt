# Test plugins.
#  - crvios_c_examples (plain C11, -pedantic): estimator imu_dead_reckoning and
#    policy fixed_decimation; a regular plugin, listed by `crvios plugins`.
#  - crvios_broken, crvios_abi2_only: faulty fixtures for the conformance
#    suite and the loader tests, built OUTSIDE the plugin directory (and
#    never installed) so that no search path finds them by accident.
crvios_add_plugin(c_examples SOURCES
  c_examples/library.c c_examples/imu_dead_reckoning.c c_examples/fixed_decimation.c c_examples/c_params.c
  LINK m)
set_target_properties(c_examples PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(c_examples PRIVATE -pedantic)

set(CRVIOS_BROKEN_PLUGIN_DIR ${CMAKE_BINARY_DIR}/tests/broken_plugins CACHE INTERNAL "faulty test plugins")
function(crvios_add_broken_fixture target)
  add_library(${target} MODULE ${ARGN})
  target_link_libraries(${target} PRIVATE crvios::plugin_api m)
  set_target_properties(${target} PROPERTIES PREFIX "" OUTPUT_NAME "crvios_${target}"
    C_STANDARD 11 C_EXTENSIONS OFF C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${CRVIOS_BROKEN_PLUGIN_DIR})
  crvios_warnings(${target})
endfunction()
crvios_add_broken_fixture(broken broken/broken.c)
crvios_add_broken_fixture(abi2_only broken/abi2_only.c)
add_custom_target(crvios_test_plugins DEPENDS c_examples broken abi2_only)
