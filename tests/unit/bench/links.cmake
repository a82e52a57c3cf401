# The bench tests render their sequence with the simulator (test support) and
# load the msckf and C example plugins from the build tree.
target_link_libraries(test_bench PRIVATE crvios_test_support)
add_dependencies(test_bench msckf c_examples)
