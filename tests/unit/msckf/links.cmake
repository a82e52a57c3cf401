target_link_libraries(test_${module} PRIVATE crvios_estimator_common msckf_core crvios_test_support)
# test_plugin_runs.cpp loads the msckf plugin through the host.
add_dependencies(test_msckf msckf)
add_dependencies(test_msckf crvios-estimator-worker)
