# The conformance suite on every plugin library the project builds (one
# ctest per library, label "conformance"), on the deliberately broken
# fixtures (expected to fail, with each planted fault named), and the CLI
# around it.
#
# The plugin libraries are collected at the end of configuration (deferred),
# so that plugins/, policies/ and tests/plugins/ have all been read: every
# MODULE library whose output directory is the plugin directory is one.

function(crvios_collect_plugin_targets dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  set(found "")
  foreach(t ${targets})
    get_target_property(type ${t} TYPE)
    get_target_property(outdir ${t} LIBRARY_OUTPUT_DIRECTORY)
    if(type STREQUAL "MODULE_LIBRARY" AND outdir STREQUAL CRVIOS_PLUGIN_OUTPUT_DIR)
      list(APPEND found ${t})
    endif()
  endforeach()
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub ${subdirs})
    crvios_collect_plugin_targets(${sub} sub_found)
    list(APPEND found ${sub_found})
  endforeach()
  set(${out} ${found} PARENT_SCOPE)
endfunction()

function(crvios_add_conformance_tests)
  crvios_collect_plugin_targets(${PROJECT_SOURCE_DIR} plugin_targets)
  list(REMOVE_DUPLICATES plugin_targets)
  foreach(t ${plugin_targets})
    add_test(NAME conformance.${t} COMMAND crvios conformance $<TARGET_FILE:${t}> --timeout 60)
    set_tests_properties(conformance.${t} PROPERTIES LABELS conformance TIMEOUT 1200)
    crvios_test_cost(conformance.${t})
  endforeach()
  message(STATUS "crvios: conformance tests for plugin libraries: ${plugin_targets}")
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL crvios_add_conformance_tests)

set(broken_dir ${CRVIOS_BROKEN_PLUGIN_DIR})
add_test(NAME conformance.broken_fixtures
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_broken.py $<TARGET_FILE:crvios>
          ${broken_dir}/crvios_broken.so ${broken_dir}/crvios_abi2_only.so
          ${broken_dir}/crvios_broken_policy.so)
set_tests_properties(conformance.broken_fixtures PROPERTIES LABELS conformance TIMEOUT 600)
crvios_test_cost(conformance.broken_fixtures)

add_test(NAME conformance.cli
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_cli.py $<TARGET_FILE:crvios> ${broken_dir})
set_tests_properties(conformance.cli PROPERTIES LABELS conformance TIMEOUT 600)
