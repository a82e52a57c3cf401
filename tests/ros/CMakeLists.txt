# ROS 1: bag input (`crvios run --dataset file.bag`) and the crvios_ros node.
# Without ROS (ros/CMakeLists.txt found none) each test is one visible skip.
set(ros_tests ros.bag ros.node_e2e)
if(NOT CRVIOS_ROS_FOUND)
  foreach(name ${ros_tests})
    add_test(NAME ${name} COMMAND sh -c "echo 'skipped: ROS 1 not found at configure time (see ros/README.md to install it)'; exit 77")
    set_tests_properties(${name} PROPERTIES LABELS ros SKIP_RETURN_CODE 77 TIMEOUT 10)
  endforeach()
  return()
endif()

add_executable(test_rosbag test_bag_run.cpp test_bag_broken.cpp)
target_include_directories(test_rosbag PRIVATE ${PROJECT_SOURCE_DIR}/tests/unit/dataset)
target_link_libraries(test_rosbag PRIVATE crvios_doctest_main crvios_rosbag crvios_test_support)
target_compile_definitions(test_rosbag PRIVATE CRVIOS_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(test_rosbag msckf)
crvios_warnings(test_rosbag)
add_test(NAME ros.bag COMMAND test_rosbag)
# Its rendered sequence and bag (tmp/bag_run) are ros.node_e2e's input.
set_tests_properties(ros.bag PROPERTIES LABELS ros TIMEOUT 120 FIXTURES_SETUP ros_bag)
crvios_test_cost(ros.bag)

if(NOT CRVIOS_ROS_NODE_FOUND)
  add_test(NAME ros.node_e2e COMMAND sh -c "echo 'skipped: roscpp/tf2_ros/nav_msgs not found at configure time (see ros/README.md)'; exit 77")
  set_tests_properties(ros.node_e2e PROPERTIES LABELS ros SKIP_RETURN_CODE 77 TIMEOUT 10)
else()
  add_test(NAME ros.node_e2e
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/node_e2e.py $<TARGET_FILE:crvios> $<TARGET_FILE:crvios_ros>
            ${CMAKE_CURRENT_BINARY_DIR}/tmp/bag_run ${CMAKE_CURRENT_BINARY_DIR}/node_e2e)
  set_tests_properties(ros.node_e2e PROPERTIES LABELS "ros;e2e" SKIP_RETURN_CODE 77 TIMEOUT 120
    FIXTURES_REQUIRED ros_bag)
endif()
