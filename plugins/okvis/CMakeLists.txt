# okvis: stereo keyframe-based visual-inertial optimization after OKVIS
# (Leutenegger et al., IJRR 2015). The estimator (front-end, window,
# marginalization) is a static library, okvis_core, so that unit tests drive
# it without the ABI; the plugin module adds the ABI glue. okvis_core links
# crvios_optimization, the one target with Ceres.
file(GLOB_RECURSE okvis_core_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/frontend/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/backend/*.cpp)
add_library(okvis_core STATIC ${okvis_core_sources} ${CMAKE_CURRENT_SOURCE_DIR}/src/estimator.cpp)
target_include_directories(okvis_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(okvis_core PUBLIC crvios_optimization crvios_estimator_common Eigen3::Eigen ${OpenCV_LIBS})
set_target_properties(okvis_core PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
crvios_warnings(okvis_core)

crvios_add_plugin(okvis SOURCES src/plugin.cpp LINK okvis_core)
