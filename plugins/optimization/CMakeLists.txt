# Shared optimization library of the estimators: IMU preintegration and
# factor, reprojection factors, pose manifold, marginalization prior, solver
# options (vins, okvis), and the initializers' alignment and the stereo
# dynamic initializer (msckf, okvis). The ONLY target that links Ceres: the
# policies never link it, so they never load Ceres, glog or gflags (whose
# never-freed registries LeakSanitizer reports on unload).
# Static and PIC, hidden visibility, like crvios_estimator_common.
file(GLOB crvios_optimization_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(crvios_optimization STATIC ${crvios_optimization_sources})
add_library(crvios::optimization ALIAS crvios_optimization)
target_include_directories(crvios_optimization PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(crvios_optimization PUBLIC crvios_estimator_common Ceres::ceres Eigen3::Eigen)
set_target_properties(crvios_optimization PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  C_VISIBILITY_PRESET hidden
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
crvios_warnings(crvios_optimization)
