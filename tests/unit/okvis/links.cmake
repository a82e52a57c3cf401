# The okvis tests drive okvis_core directly (front-end, estimator) on frames
# the host's simulator renders, and the plugin through the host.
target_link_libraries(test_${module} PRIVATE okvis_core crvios_test_support crvios_host)
add_dependencies(test_${module} okvis)
# The test is registered after this file is read: its timeout is set once
# the directory is processed.
cmake_language(DEFER CALL set_tests_properties unit.okvis PROPERTIES TIMEOUT 180)
