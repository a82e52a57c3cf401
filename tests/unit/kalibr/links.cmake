# Kalibr calibration input: the dataset tests' fixture for small folders,
# the test support for rendered sequences and runs, the msckf plugin for the
# end-to-end comparison.
target_include_directories(test_${module} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/unit/dataset)
target_link_libraries(test_${module} PRIVATE crvios_test_support)
add_dependencies(test_${module} msckf)
