# Code shared by the estimator plugins (msckf, vins, okvis): feature
# front-end (frontend/), IMU propagation, geometry and triangulation (imu/,
# geometry/, triangulation/), and the glue between the SDK and an estimator
# (plugin/: calibration, images, canonical parameters, state and statistics
# out, config). Camera models, SO(3) helpers and the CPU clock come from the
# neutral library crvios::core (libs/core), which the host links too. A static PIC library
# linked into each plugin; hidden visibility so that nothing of it leaks out
# of a plugin's .so besides crvios_entry.
file(GLOB_RECURSE crvios_common_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(crvios_estimator_common STATIC ${crvios_common_sources})
add_library(crvios::estimator_common ALIAS crvios_estimator_common)
target_include_directories(crvios_estimator_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# No Ceres here until code in it uses Ceres: linking it made every plugin
# load glog/gflags, whose never-freed registries LeakSanitizer reports once
# the host unloads the plugin.
target_link_libraries(crvios_estimator_common PUBLIC crvios::plugin_api crvios::core Eigen3::Eigen ${OpenCV_LIBS}
  nlohmann_json::nlohmann_json)
set_target_properties(crvios_estimator_common PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  C_VISIBILITY_PRESET hidden
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
crvios_warnings(crvios_estimator_common)
