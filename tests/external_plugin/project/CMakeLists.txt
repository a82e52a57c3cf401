# An out-of-tree plugin, built only against the installed crvios package:
# what a third-party author writes. Used by the external_plugin test.
cmake_minimum_required(VERSION 3.22)
project(crvios_external_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(crvios REQUIRED)
# Say where the package and its headers came from, so that the test can
# check they are the installed ones (not the source or build tree).
get_target_property(crvios_includes crvios::plugin_api INTERFACE_INCLUDE_DIRECTORIES)
message(STATUS "crvios package: ${crvios_DIR}")
message(STATUS "crvios includes: ${crvios_includes}")
crvios_add_external_plugin(crvios_external_cpu_guard cpu_guard.cpp)
target_compile_options(crvios_external_cpu_guard PRIVATE -Wall -Wextra -Wpedantic -Werror)
