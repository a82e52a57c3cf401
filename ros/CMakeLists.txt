# ROS 1 support: bag input and output for the crvios executable (`crvios run
# --dataset file.bag`, `crvios asl2bag`) and the ROS node crvios_ros. Built
# only where ROS 1 is found (Debian 12: see ros/README.md for the packages);
# nothing here is compiled otherwise, and the tests in tests/ros skip.
#   CRVIOS_ROS=AUTO (default): build when found; ON: fail when not; OFF: never.
set(CRVIOS_ROS AUTO CACHE STRING "ROS 1 bag input and the crvios_ros node: AUTO, ON or OFF")
set_property(CACHE CRVIOS_ROS PROPERTY STRINGS AUTO ON OFF)
set(CRVIOS_ROS_FOUND OFF)
set(CRVIOS_ROS_NODE_FOUND OFF)
# Debian's ROS packages ship pkg-config files that name packages it does not
# ship (pluginlib), and catkin CMake configs: the libraries are found by name.
function(crvios_find_ros_libs target)
  set(libs "")
  foreach(name ${ARGN})
    find_library(CRVIOS_ROS_LIB_${name} ${name})
    if(NOT CRVIOS_ROS_LIB_${name})
      set(${target}_FOUND OFF PARENT_SCOPE)
      return()
    endif()
    list(APPEND libs ${CRVIOS_ROS_LIB_${name}})
  endforeach()
  add_library(${target} INTERFACE IMPORTED)
  set_target_properties(${target} PROPERTIES INTERFACE_LINK_LIBRARIES "${libs}")
  set(${target}_FOUND ON PARENT_SCOPE)
endfunction()

if(NOT CRVIOS_ROS STREQUAL "OFF")
  find_path(CRVIOS_ROS_BAG_DIR rosbag/bag.h)
  # rosbag/bag.h includes <pluginlib/class_loader.hpp>, which includes
  # class_loader, rcpputils, rcutils and ament_index_cpp headers: Debian
  # keeps each in a folder of its own name (/usr/include/<name>/<name>/).
  set(CRVIOS_ROS_NESTED_INCLUDES "")
  set(CRVIOS_ROS_NESTED_FOUND ON)
  foreach(name pluginlib class_loader rcpputils rcutils ament_index_cpp)
    find_path(CRVIOS_ROS_NESTED_${name} ${name} PATH_SUFFIXES ${name} NO_CACHE)
    if(CRVIOS_ROS_NESTED_${name} AND IS_DIRECTORY ${CRVIOS_ROS_NESTED_${name}}/${name})
      list(APPEND CRVIOS_ROS_NESTED_INCLUDES ${CRVIOS_ROS_NESTED_${name}})
    else()
      set(CRVIOS_ROS_NESTED_FOUND OFF)
    endif()
  endforeach()
  find_path(CRVIOS_ROS_MSGS_DIR sensor_msgs/Image.h)
  find_path(CRVIOS_ROS_NAV_MSGS_DIR nav_msgs/Odometry.h)
  find_path(CRVIOS_ROS_DIAG_MSGS_DIR diagnostic_msgs/DiagnosticArray.h)
  find_path(CRVIOS_ROS_TF2_DIR tf2_ros/transform_broadcaster.h)
  crvios_find_ros_libs(crvios_ros_bag_libs rosbag_storage roslz4 roscpp_serialization rostime cpp_common console_bridge)
  crvios_find_ros_libs(crvios_ros_node_libs roscpp rosconsole xmlrpcpp tf2_ros tf2 message_filters)
  if(crvios_ros_bag_libs_FOUND AND CRVIOS_ROS_BAG_DIR AND CRVIOS_ROS_NESTED_FOUND AND CRVIOS_ROS_MSGS_DIR)
    set(CRVIOS_ROS_FOUND ON)
    if(crvios_ros_node_libs_FOUND AND CRVIOS_ROS_NAV_MSGS_DIR AND CRVIOS_ROS_DIAG_MSGS_DIR AND CRVIOS_ROS_TF2_DIR)
      set(CRVIOS_ROS_NODE_FOUND ON)
    endif()
  elseif(CRVIOS_ROS STREQUAL "ON")
    message(FATAL_ERROR "CRVIOS_ROS=ON but ROS 1 (rosbag_storage, sensor_msgs) was not found; see ros/README.md")
  endif()
endif()
message(STATUS "crvios: ROS 1 bag support ${CRVIOS_ROS_FOUND}, crvios_ros node ${CRVIOS_ROS_NODE_FOUND}")
set(CRVIOS_ROS_FOUND ${CRVIOS_ROS_FOUND} PARENT_SCOPE)
set(CRVIOS_ROS_NODE_FOUND ${CRVIOS_ROS_NODE_FOUND} PARENT_SCOPE)
if(NOT CRVIOS_ROS_FOUND)
  return()
endif()

add_library(crvios_rosbag STATIC bag/bag_reader.cpp bag/bag_writer.cpp bag/image_convert.cpp)
target_include_directories(crvios_rosbag PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(crvios_rosbag SYSTEM PUBLIC ${CRVIOS_ROS_NESTED_INCLUDES})
target_link_libraries(crvios_rosbag PUBLIC crvios_host crvios_ros_bag_libs Boost::filesystem)
crvios_warnings(crvios_rosbag)

# The crvios executable reads and writes bags.
target_sources(crvios PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/bag/cmd_asl2bag.cpp)
target_include_directories(crvios PRIVATE ${PROJECT_SOURCE_DIR}/host/app)
target_link_libraries(crvios PRIVATE crvios_rosbag)

if(CRVIOS_ROS_NODE_FOUND)
  add_subdirectory(node)
endif()
