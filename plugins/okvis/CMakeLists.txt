# okvis: stereo keyframe-based visual-inertial optimization after OKVIS
# (Leutenegger et al., IJRR 2015). The estimator (front-end, window,
# marginalization) is a static library, okvis_core, so that unit tests drive
# it without the ABI; the plugin module adds the ABI glue. okvis_core links
# crvios_optimization, the one target with Ceres.
file(GLOB_RECURSE okvis_core_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/frontend/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/backend/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/init/*.cpp)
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

# The Harris response is a loop over every pixel of both images per frame; at
# -O2 GCC keeps its 3-tap sums scalar, and -O3 (unrolling, vectorization)
# makes it about 2.7 times faster (0.95 against 2.6 ms per 752 x 480 image
# here). No fast-math, so the arithmetic is the same.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/frontend/detector.cpp
  PROPERTIES COMPILE_OPTIONS "$<$<NOT:$<CONFIG:Debug>>:-O3>")
