# Tests. Unit tests: one doctest executable per folder tests/unit/<module>/,
# registered with ctest under the label "unit". Other folders (conformance,
# e2e, test plugins ...) add themselves through their own CMakeLists.txt.
# On a clean clone ctest has no timing history and starts tests in definition
# order, so a long test started last stretches the run on 2 cores. COST makes
# the long ones start first: seconds of the normal build on a 2-core machine
# (ctest's own CTestCostData); a rough order is all that matters. Every test
# definition calls crvios_test_cost(NAME) after its other properties.
set(CRVIOS_TEST_COSTS
  unit.vins 49 unit.msckf 48 unit.sim 36 bench.smoke 28 unit.bench 23
  conformance.vins 21 conformance.msckf 18 unit.plot 16 unit.kalibr 14
  conformance.glue_example 13 conformance.c_examples 11 conformance.broken_fixtures 10
  unit.realism 9 conformance.external_plugin 8 unit.estimator_common 5
  sweep.parallel_resume 60 sweep.slurm 50 unit.okvis 33 ros.bag 28 conformance.okvis 20
  CACHE INTERNAL "test name, cost pairs")
function(crvios_test_cost test_name)
  list(FIND CRVIOS_TEST_COSTS ${test_name} at)
  if(at GREATER_EQUAL 0)
    math(EXPR at "${at} + 1")
    list(GET CRVIOS_TEST_COSTS ${at} cost)
    set_tests_properties(${test_name} PROPERTIES COST ${cost})
  endif()
endfunction()

add_library(crvios_doctest_main STATIC ${CMAKE_CURRENT_SOURCE_DIR}/doctest_main.cpp)
target_link_libraries(crvios_doctest_main PUBLIC doctest::doctest)

# Where tests find the shared EuRoC material; tests skip visibly without it.
set(CRVIOS_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "shared/data folder")

# Test folders whose files each define the same helper names (frame periods,
# JSON readers) in anonymous namespaces: compiled file by file when the rest
# is a unity build (scripts/test.sh).
set(CRVIOS_TESTS_WITHOUT_UNITY_BUILD policies reliability)

file(GLOB unit_dirs RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/unit CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*)
foreach(module ${unit_dirs})
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/unit/${module})
    file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${module}/*.cpp)
    if(sources)
      add_executable(test_${module} ${sources})
      if(module IN_LIST CRVIOS_TESTS_WITHOUT_UNITY_BUILD)
        set_target_properties(test_${module} PROPERTIES UNITY_BUILD OFF)
      endif()
      # A test folder named after a host module links only that module.
      if(module IN_LIST CRVIOS_HOST_MODULES)
        target_link_libraries(test_${module} PRIVATE crvios_doctest_main crvios_host_${module})
      else()
        target_link_libraries(test_${module} PRIVATE crvios_doctest_main crvios_host)
      endif()
      if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${module}/links.cmake)
        include(${CMAKE_CURRENT_SOURCE_DIR}/unit/${module}/links.cmake)
      endif()
      target_compile_definitions(test_${module} PRIVATE
        CRVIOS_SHARED_DATA_DIR="${CRVIOS_SHARED_DATA_DIR}"
        CRVIOS_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
      crvios_warnings(test_${module})
      add_test(NAME unit.${module} COMMAND test_${module})
      set_tests_properties(unit.${module} PROPERTIES LABELS unit TIMEOUT 900)
      crvios_test_cost(unit.${module})
    endif()
  endif()
endforeach()

# Shared by tests/plugins (where the faulty fixtures are built) and the
# e2e/conformance tests that load them; set here because the subfolders are
# configured in name order and e2e comes before plugins.
set(CRVIOS_BROKEN_PLUGIN_DIR ${CMAKE_BINARY_DIR}/tests/broken_plugins)

file(GLOB children RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
foreach(child ${children})
  get_filename_component(dir ${child} DIRECTORY)
  add_subdirectory(${dir})
endforeach()

