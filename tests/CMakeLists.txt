# Tests. Unit tests: one doctest executable per folder tests/unit/<module>/,
# registered with ctest under the label "unit". Other folders (conformance,
# e2e, test plugins ...) add themselves through their own CMakeLists.txt.
add_library(crvios_doctest_main STATIC ${CMAKE_CURRENT_SOURCE_DIR}/doctest_main.cpp)
target_link_libraries(crvios_doctest_main PUBLIC doctest::doctest)

# Where tests find the shared EuRoC material; tests skip visibly without it.
set(CRVIOS_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "shared/data folder")

file(GLOB unit_dirs RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/unit CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*)
foreach(module ${unit_dirs})
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/unit/${module})
    file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${module}/*.cpp)
    if(sources)
      add_executable(test_${module} ${sources})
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
      set_tests_properties(unit.${module} PROPERTIES LABELS unit)
    endif()
  endif()
endforeach()

file(GLOB children RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
foreach(child ${children})
  get_filename_component(dir ${child} DIRECTORY)
  add_subdirectory(${dir})
endforeach()
