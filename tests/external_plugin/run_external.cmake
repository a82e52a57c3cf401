# Installs the crvios build to a scratch prefix, builds the out-of-tree
# plugin in project/ against it with find_package(crvios), and runs the
# installed `crvios conformance` on the result.
#   cmake -DBUILD_DIR=... -DWORK_DIR=... -DGENERATOR=... -P run_external.cmake
foreach(v BUILD_DIR WORK_DIR GENERATOR)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_external.cmake: ${v} not set")
  endif()
endforeach()
set(src ${CMAKE_CURRENT_LIST_DIR}/project)
set(prefix ${WORK_DIR}/prefix)
set(build ${WORK_DIR}/build)
file(REMOVE_RECURSE ${WORK_DIR})

function(step name)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "external plugin test: ${name} failed (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "${name}: ok")
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

step("install crvios to ${prefix}" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
# Only the scratch prefix may provide the package: no package registry, no
# system prefixes.
step("configure the external plugin" ${CMAKE_COMMAND} -S ${src} -B ${build} -G ${GENERATOR}
     -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=RelWithDebInfo
     -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF
     -DCMAKE_FIND_USE_CMAKE_SYSTEM_PATH=OFF)
foreach(expected "crvios package: ${prefix}/" "crvios includes: ${prefix}/include")
  string(FIND "${step_output}" "${expected}" at)
  if(at LESS 0)
    message(FATAL_ERROR "external plugin test: configured against the wrong crvios (expected '${expected}'):\n${step_output}")
  endif()
endforeach()
message(STATUS "found the installed package and headers under ${prefix}")
step("build the external plugin" ${CMAKE_COMMAND} --build ${build})
set(plugin ${build}/crvios_external_cpu_guard.so)
if(NOT EXISTS ${plugin})
  message(FATAL_ERROR "external plugin test: ${plugin} was not built")
endif()
step("installed crvios conformance on it" ${prefix}/bin/crvios conformance ${plugin} --json)
string(FIND "${step_output}" "\"passed\": true" at)
if(at LESS 0)
  message(FATAL_ERROR "external plugin test: the report does not say passed:\n${step_output}")
endif()
step("installed crvios lists it through CRVIOS_PLUGIN_PATH"
     ${CMAKE_COMMAND} -E env CRVIOS_PLUGIN_PATH=${build} ${prefix}/bin/crvios plugins --json)
string(FIND "${step_output}" "\"external_cpu_guard\"" at)
if(at LESS 0)
  message(FATAL_ERROR "external plugin test: crvios plugins does not list external_cpu_guard:\n${step_output}")
endif()
