# crvios_host: everything the executable does, as a library the tests link.
# Modules live in src/<module>/; their public headers in
# include/crvios/host/. New files are picked up without editing this file.
file(GLOB_RECURSE CRVIOS_HOST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(crvios_host STATIC ${CRVIOS_HOST_SOURCES})
target_include_directories(crvios_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(crvios_host PUBLIC crvios::plugin_api Eigen3::Eigen nlohmann_json::nlohmann_json
  ${OpenCV_LIBS} yaml-cpp Boost::filesystem Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(crvios_host PUBLIC
  CRVIOS_VERSION="${PROJECT_VERSION}"
  CRVIOS_PLUGIN_BUILD_DIR="${CRVIOS_PLUGIN_OUTPUT_DIR}"
  CRVIOS_PLUGIN_INSTALL_DIR="${CMAKE_INSTALL_PREFIX}/${CRVIOS_PLUGIN_INSTALL_DIR}"
  CRVIOS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
crvios_warnings(crvios_host)

file(GLOB CRVIOS_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
add_executable(crvios ${CRVIOS_CLI_SOURCES})
target_link_libraries(crvios PRIVATE crvios_host CLI11::CLI11)
crvios_warnings(crvios)
install(TARGETS crvios RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
