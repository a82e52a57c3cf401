# vins: monocular sliding-window visual-inertial optimization after VINS-Mono
# (Qin, Li, Shen, T-RO 2018). The estimator (initialization, sliding window,
# marginalization) is a static library, vins_core, so that unit tests drive
# it without images or the ABI; the plugin module adds the shared mono
# front-end and the ABI glue. vins_core links crvios_optimization, the one
# target with Ceres.
file(GLOB_RECURSE vins_core_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/initialization/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/backend/*.cpp)
if(NOT vins_core_sources)
  return()  # the module is being built up: nothing to compile yet
endif()
add_library(vins_core STATIC ${vins_core_sources})
target_include_directories(vins_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vins_core PUBLIC crvios_optimization crvios_estimator_common Eigen3::Eigen ${OpenCV_LIBS})
set_target_properties(vins_core PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
crvios_warnings(vins_core)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/plugin.cpp)
  crvios_add_plugin(vins SOURCES src/plugin.cpp LINK vins_core)
endif()
