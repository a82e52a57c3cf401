# crvios_ros: the host's player on live ROS topics (main.cpp says how to run it).
add_executable(crvios_ros main.cpp live_source.cpp node_observer.cpp)
target_include_directories(crvios_ros PRIVATE ${PROJECT_SOURCE_DIR}/ros)
target_link_libraries(crvios_ros PRIVATE crvios_rosbag crvios_ros_node_libs)
crvios_warnings(crvios_ros)
install(TARGETS crvios_ros RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
