# The host is a set of module libraries, one per folder src/<module>/
# (crvios_host_<module>), so that a module and its tests build without the
# others. A module that uses other modules names them in
# src/<module>/module.cmake:  set(CRVIOS_MODULE_DEPS dataset plugin_host)
# Public headers live in include/crvios/host/. crvios_host links them all.
set(CRVIOS_HOST_COMMON_LIBS crvios::plugin_api crvios::core Eigen3::Eigen nlohmann_json::nlohmann_json
  ${OpenCV_LIBS} yaml-cpp Boost::filesystem Threads::Threads ${CMAKE_DL_LIBS})
set(CRVIOS_HOST_DEFINITIONS
  CRVIOS_VERSION="${PROJECT_VERSION}"
  CRVIOS_PLUGIN_BUILD_DIR="${CRVIOS_PLUGIN_OUTPUT_DIR}"
  CRVIOS_PLUGIN_INSTALL_DIR="${CMAKE_INSTALL_PREFIX}/${CRVIOS_PLUGIN_INSTALL_DIR}"
  CRVIOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

file(GLOB module_dirs RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*)
set(CRVIOS_HOST_MODULES "")
foreach(module ${module_dirs})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/*.cpp)
  if(sources)
    add_library(crvios_host_${module} STATIC ${sources})
    target_include_directories(crvios_host_${module} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(crvios_host_${module} PUBLIC ${CRVIOS_HOST_COMMON_LIBS})
    target_compile_definitions(crvios_host_${module} PUBLIC ${CRVIOS_HOST_DEFINITIONS})
    crvios_warnings(crvios_host_${module})
    list(APPEND CRVIOS_HOST_MODULES ${module})
  endif()
endforeach()
foreach(module ${CRVIOS_HOST_MODULES})
  set(CRVIOS_MODULE_DEPS "")
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/module.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/src/${module}/module.cmake)
  endif()
  if(NOT module STREQUAL "core")
    list(APPEND CRVIOS_MODULE_DEPS core)
  endif()
  list(REMOVE_DUPLICATES CRVIOS_MODULE_DEPS)
  foreach(dep ${CRVIOS_MODULE_DEPS})
    target_link_libraries(crvios_host_${module} PUBLIC crvios_host_${dep})
  endforeach()
endforeach()

# Where an install puts the worker of estimator isolation (run/isolated_estimator.cpp).
set_source_files_properties(src/run/isolated_estimator.cpp PROPERTIES COMPILE_DEFINITIONS
  CRVIOS_WORKER_INSTALL_PATH="${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/crvios-estimator-worker")

add_library(crvios_host INTERFACE)
foreach(module ${CRVIOS_HOST_MODULES})
  target_link_libraries(crvios_host INTERFACE crvios_host_${module})
endforeach()
set(CRVIOS_HOST_MODULES ${CRVIOS_HOST_MODULES} PARENT_SCOPE)

file(GLOB CRVIOS_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
add_executable(crvios ${CRVIOS_CLI_SOURCES})
target_link_libraries(crvios PRIVATE crvios_host CLI11::CLI11)
# Only for app/cmd_bench.cpp, which still replays msckf's front-end for its
# stage timings; goes away once bench reads them through the ABI.
target_link_libraries(crvios PRIVATE crvios::estimator_common)
crvios_warnings(crvios)

# The child process of estimator isolation "process" (run/isolated_estimator.hpp);
# the host finds it next to its own executable.
add_executable(crvios-estimator-worker worker/estimator_worker.cpp src/run/worker_channel.cpp
  src/run/fault_injection.cpp)
target_include_directories(crvios-estimator-worker PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(crvios-estimator-worker PRIVATE crvios_host_plugin_host)
crvios_warnings(crvios-estimator-worker)
add_dependencies(crvios crvios-estimator-worker)
install(TARGETS crvios-estimator-worker RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS crvios RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# `crvios plot` runs these from <prefix>/share/crvios/scripts in an install.
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/plot_run.py ${PROJECT_SOURCE_DIR}/scripts/plot_trajectory.py
  ${PROJECT_SOURCE_DIR}/scripts/plot_adaptation.py DESTINATION ${CMAKE_INSTALL_DATADIR}/crvios/scripts)
