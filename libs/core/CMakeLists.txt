# crvios_core: the neutral code that both the host (the simulator, bench,
# run) and the estimator plugins need, in the role basalt-headers plays for
# basalt: camera models, SO(3) helpers, splines, the CPU clocks, the
# percentile used in reports and the nesting limit of every JSON text read
# (the host's and the plugins'). It depends on the ABI types and Eigen only,
# so that host/ never includes plugins/ and plugins never include host/.
#
# Static and PIC: it is linked into the crvios executable and into plugin
# .so files. Hidden visibility, so that nothing of it leaks out of a plugin
# besides crvios_entry. Internal: not installed; an outside plugin needs only
# crvios::plugin_api.
file(GLOB_RECURSE crvios_core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(crvios_core STATIC ${crvios_core_sources})
add_library(crvios::core ALIAS crvios_core)
target_include_directories(crvios_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(crvios_core PUBLIC crvios::plugin_api Eigen3::Eigen)
set_target_properties(crvios_core PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  C_VISIBILITY_PRESET hidden
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
crvios_warnings(crvios_core)
