# Test plugins.
#  - crvios_c_examples (plain C11, -pedantic): estimator imu_dead_reckoning and
#    policy fixed_decimation; a regular plugin, listed by `crvios plugins`.
#  - crvios_glue_example (C++): estimator mono_example, the smallest
#    estimator on the shared estimator glue (plugins/common .../plugin/); a
#    regular plugin, so the conformance suite runs on it.
#  - crvios_broken, crvios_broken_policy, crvios_abi2_only, crvios_diverging:
#    faulty fixtures (an estimator, a policy, an ABI-2-only library, an
#    estimator whose state diverges on a chosen frame, and in the same library
#    crash_on_frame / hang_on_frame for estimator isolation) for the conformance
#    suite, the loader tests and the host's divergence detection, built OUTSIDE the plugin directory (and
#    never installed) so that no search path finds them by accident.
crvios_add_plugin(c_examples SOURCES
  c_examples/library.c c_examples/imu_dead_reckoning.c c_examples/fixed_decimation.c c_examples/c_params.c
  LINK m)
# Never a unity build: each example is a stand-alone C file a plugin author
# copies, with its own file-scope names and feature-test macros.
set_target_properties(c_examples PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF UNITY_BUILD OFF)
target_compile_options(c_examples PRIVATE -pedantic)

crvios_add_plugin(glue_example SOURCES glue_example/mono_example.cpp LINK crvios::estimator_common)

function(crvios_add_broken_fixture target)
  add_library(${target} MODULE ${ARGN})
  target_link_libraries(${target} PRIVATE crvios::plugin_api m)
  set_target_properties(${target} PROPERTIES PREFIX "" OUTPUT_NAME "crvios_${target}"
    C_STANDARD 11 C_EXTENSIONS OFF C_VISIBILITY_PRESET hidden
    LIBRARY_OUTPUT_DIRECTORY ${CRVIOS_BROKEN_PLUGIN_DIR})
  crvios_warnings(${target})
endfunction()
crvios_add_broken_fixture(broken broken/broken.c)
crvios_add_broken_fixture(broken_policy broken/broken_policy.c)
crvios_add_broken_fixture(abi2_only broken/abi2_only.c)
crvios_add_broken_fixture(diverging broken/diverging.c)
add_custom_target(crvios_test_plugins DEPENDS c_examples glue_example broken broken_policy abi2_only diverging)

# The ABI headers compile on their own as C11 and as C++17 with
# -Wall -Wextra -pedantic -Werror (always, whatever CRVIOS_WERROR says): one
# translation unit per header, so that a header missing one of its own
# includes is caught too. The C++ SDK header is checked as C++17. Part of
# `all`: a header that stops compiling breaks the build.
file(GLOB abi_headers RELATIVE ${PROJECT_SOURCE_DIR}/plugin_api/include CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/plugin_api/include/crvios/*.h)
set(header_check_sources "")
foreach(h ${abi_headers} crvios/sdk/plugin.hpp)
  string(MAKE_C_IDENTIFIER ${h} stem)
  set(cpp ${CMAKE_CURRENT_BINARY_DIR}/header_check/${stem}.cpp)
  file(CONFIGURE OUTPUT ${cpp} CONTENT "#include <${h}>\nint crvios_header_check_cpp_${stem}(void);\nint crvios_header_check_cpp_${stem}(void) { return 0; }\n")
  list(APPEND header_check_sources ${cpp})
  if(h MATCHES "\\.h$")
    set(c ${CMAKE_CURRENT_BINARY_DIR}/header_check/${stem}.c)
    file(CONFIGURE OUTPUT ${c} CONTENT "#include <${h}>\nint crvios_header_check_c_${stem}(void);\nint crvios_header_check_c_${stem}(void) { return 0; }\n")
    list(APPEND header_check_sources ${c})
  endif()
endforeach()
add_library(abi_header_check OBJECT ${header_check_sources})
target_link_libraries(abi_header_check PRIVATE crvios::plugin_api)
set_target_properties(abi_header_check PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
  CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
target_compile_options(abi_header_check PRIVATE -Wall -Wextra -pedantic -Werror)
