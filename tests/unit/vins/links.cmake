# The vins tests drive vins_core directly (initialization, sliding window)
# and the test support's synthetic trajectories and IMU.
set_property(TARGET test_${module} PROPERTY LINK_LIBRARIES crvios_doctest_main vins_core crvios_test_support)
# test_plugin_runs.cpp loads the vins plugin through the host.
target_link_libraries(test_${module} PRIVATE crvios_host)
add_dependencies(test_${module} vins)
# test_window_problem.cpp drives the window's solve directly (a private
# header of the back-end).
target_include_directories(test_${module} PRIVATE ${PROJECT_SOURCE_DIR}/plugins/vins/src/backend)
