# msckf: stereo MSCKF estimator. The filter is a static library (msckf_core)
# so that unit tests drive it directly, without images; the plugin module
# adds the front-end and the ABI glue. It links crvios_optimization (Ceres)
# for the shared dynamic initializer's bundle adjustment.
add_library(msckf_core STATIC
  src/filter.cpp
  src/estimator_core.cpp
  src/online_calibration.cpp
  src/initialization.cpp)
target_include_directories(msckf_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(msckf_core PUBLIC crvios_optimization crvios_estimator_common Eigen3::Eigen)
set_target_properties(msckf_core PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
crvios_warnings(msckf_core)

crvios_add_plugin(msckf SOURCES src/plugin.cpp LINK msckf_core)
