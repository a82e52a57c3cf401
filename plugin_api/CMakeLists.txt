# The stable C ABI: headers only. Exported as crvios::plugin_api so that an
# outside project builds a plugin with find_package(crvios).
add_library(plugin_api INTERFACE)
add_library(crvios::plugin_api ALIAS plugin_api)
target_include_directories(plugin_api INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(plugin_api INTERFACE c_std_11)
set_target_properties(plugin_api PROPERTIES EXPORT_NAME plugin_api)

install(DIRECTORY include/crvios DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS plugin_api EXPORT crviosTargets)
install(EXPORT crviosTargets NAMESPACE crvios:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/crvios)

include(CMakePackageConfigHelpers)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/crviosConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/crviosConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/crvios
  PATH_VARS CRVIOS_PLUGIN_INSTALL_DIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/crviosConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/crviosConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/crviosConfigVersion.cmake
  ${PROJECT_SOURCE_DIR}/cmake/CrviosPluginExternal.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/crvios)
